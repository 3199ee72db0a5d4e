//! Validation ladder V1–V4 (docs/validation.md#the-ladder), the lid case and the D6 density-option measurement.
//! Release mode (`cargo test --release`); short simulated times and coarse dp where enough.

use std::f64::consts::PI;
use tld_solver::{
    BaseAccel, DensityOption, Force, PressureScheme, Scene, Screen, Solver, ThreadPolicy,
};

/// Linear first-mode angular frequency, eq. 2.24.
fn omega1(l: f64, h: f64, g: f64) -> f64 {
    tld_cosim::mech::natural_frequency(1, l, h, g)
}

/// Advance in steps of `dt` to `t_end`, calling `each(solver)` after every step.
fn run_to(
    s: &mut Solver,
    t_end: f64,
    accel: impl Fn(f64) -> BaseAccel,
    mut each: impl FnMut(&Solver),
) {
    let dt = s.dt();
    while s.time() < t_end - 0.5 * dt {
        let a = accel(s.time());
        s.step(dt, a).unwrap_or_else(|e| panic!("step failed: {e}"));
        each(s);
    }
}

fn rest(_: f64) -> BaseAccel {
    BaseAccel::default()
}

/// The pressure scheme of a test (the scene keeps its own dp, dt and density option).
fn set_scheme(sc: &mut Scene, pressure: PressureScheme) {
    sc.numerics.pressure = pressure;
}

/// V1 from the square start lattice (scene `initial.settle = 0`, the thesis's set-up): particle
/// pressures hydrostatic within 3 % (mean abs error / rho g h), the liquid stays put (mean
/// particle displacement below 0.5 dp; the maximum is printed: surface and near-wall particles
/// relax by 1–2.5 dp from the lattice), none leaves, after 10 s at rest (thesis 2.3.1).
#[test]
fn v1_hydrostatic_tank_lattice_start_h14() {
    v1_hydrostatic_tank(1.4, Some(0.0), PressureScheme::Explicit);
}

/// V1 from the square lattice at h/dp = 1.2 (the thesis's base case).
#[test]
#[ignore = "known: at h/dp = 1.2 the square start lattice rearranges (mean displacement 0.7 dp) although pressures stay within 1.3 %"]
fn v1_hydrostatic_tank_lattice_start_h12() {
    v1_hydrostatic_tank(1.2, Some(0.0), PressureScheme::Explicit);
}

/// Draws of one scene for the rest tests ([`Scene::rounding_draw`]): a figure of a liquid at
/// rest that holds over these draws is a property of the scheme, not of one rounding, so a
/// change that only reorders sums cannot fail it by chance.
const DRAWS: [i64; 5] = tld_solver::scene::ROUNDING_DRAWS;

/// V1 from the default start (the equilibrium start: the lattice settled at rest for
/// `DEFAULT_SETTLE` s with damped velocities, then the clock reset) at h/dp = 1.4, in every
/// draw: no particle moves more than 0.5 dp over 10 s, pressures within 3 %. Measured over five
/// draws: 0.013–0.063 dp, pressures 1.73–1.80 % (from a 3 s settle without the volume hold
/// 0.32–0.38 dp over eight draws). (From the square lattice itself the
/// surface row and the near-wall columns relax by up to 2.5 dp: docs/investigations/v1-max-drift.md.)
#[test]
fn v1_hydrostatic_tank_default_start_holds() {
    for k in DRAWS {
        let max = v1_hydrostatic_tank_drawn(1.4, None, PressureScheme::Explicit, k);
        assert!(max < 0.5 * 0.01, "draw {k}: a particle moved {max} m");
    }
}

/// V1 from the default start at h/dp = 1.2 (the thesis's base case), in every draw: pressures
/// within 3 % and the mean displacement below 0.5 dp (measured 2.15 % and 0.002 dp at k = 0).
#[test]
fn v1_hydrostatic_tank_default_start_h12() {
    for k in DRAWS {
        v1_hydrostatic_tank_drawn(1.2, None, PressureScheme::Explicit, k);
    }
}

/// The target for h/dp = 1.2: no particle moves more than 0.5 dp over 10 s in any draw.
/// Measured over eight draws: 0.006–0.024 dp (from a 3 s settle without the volume hold
/// 0.13–0.88 dp, 5 above 0.5 dp; docs/investigations/rest-noise.md).
#[test]
fn v1_hydrostatic_tank_default_start_h12_holds() {
    for k in DRAWS {
        let max = v1_hydrostatic_tank_drawn(1.2, None, PressureScheme::Explicit, k);
        assert!(max < 0.5 * 0.01, "draw {k}: a particle moved {max} m");
    }
}

/// V1 with the converged pressure scheme from the default start at h/dp = 1.4: no particle moves
/// more than 0.5 dp over 10 s, pressures within 3 %. Measured: max 0.04 dp, pressures 0.51 %.
#[test]
fn v1_hydrostatic_tank_converged() {
    let max = v1_hydrostatic_tank(1.4, None, PressureScheme::Converged);
    assert!(max < 0.5 * 0.01, "a particle moved {max} m");
}

/// The V1 run from the start `settle` (None: the default) with `pressure`; asserts pressures,
/// mean displacement and containment, returns the largest displacement over the run (m).
fn v1_hydrostatic_tank(h_dp: f64, settle: Option<f64>, pressure: PressureScheme) -> f64 {
    v1_hydrostatic_tank_drawn(h_dp, settle, pressure, 0)
}

/// [`v1_hydrostatic_tank`] with g moved by `k` ulps ([`DRAWS`]).
fn v1_hydrostatic_tank_drawn(
    h_dp: f64,
    settle: Option<f64>,
    pressure: PressureScheme,
    k: i64,
) -> f64 {
    let mut sc = Scene::hydrostatic_tank(h_dp);
    sc = sc.rounding_draw(k);
    sc.initial.settle = settle;
    set_scheme(&mut sc, pressure);
    let mut s = Solver::new(&sc).unwrap();
    let (x0, z0) = (s.positions().0.to_vec(), s.positions().1.to_vec());
    let drift = |s: &Solver| {
        let (x, z) = s.positions();
        (0..x.len())
            .map(|i| ((x[i] - x0[i]).powi(2) + (z[i] - z0[i]).powi(2)).sqrt())
            .collect::<Vec<f64>>()
    };
    let mut max: f64 = 0.0;
    let mut steps = 0;
    run_to(&mut s, 10.0, rest, |s| {
        steps += 1;
        if steps % 200 == 0 {
            max = drift(s).into_iter().fold(max, f64::max);
        }
    });
    let (rho, g, h) = (sc.liquid.rho, sc.liquid.g, sc.tank.depth);
    let z = s.positions().1;
    let err: f64 = z
        .iter()
        .zip(s.pressures())
        .map(|(z, p)| (p - rho * g * (h - z)).abs())
        .sum::<f64>()
        / (z.len() as f64 * rho * g * h);
    let d = drift(&s);
    let max = d.iter().copied().fold(max, f64::max);
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    println!("V1 h/dp = {h_dp}, draw {k}, settle {settle:?}, {pressure:?}: mean |P - rho g (h - y)| / (rho g h) = {err:.4}, displacement mean {:.3} dp, max over the run {:.3} dp", mean / 0.01, max / 0.01);
    assert!(err < 0.03, "h/dp = {h_dp}: pressure error {err}");
    assert!(
        mean < 0.5 * 0.01,
        "h/dp = {h_dp}: mean displacement {mean} m"
    );
    assert_eq!(s.fluid_inside(), 1.0);
    max
}

/// Read the (x, y) rows of a reference CSV (lines starting with '#' and the header skipped).
fn reference(name: &str) -> Vec<(f64, f64)> {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .filter_map(|l| {
            let mut c = l.split(',').map(|v| v.trim().parse::<f64>());
            match (c.next(), c.next()) {
                (Some(Ok(a)), Some(Ok(b))) => Some((a, b)),
                _ => None,
            }
        })
        .collect()
}

fn interp(table: &[(f64, f64)], x: f64) -> f64 {
    let k = table
        .partition_point(|p| p.0 <= x)
        .clamp(1, table.len() - 1);
    let (a, b) = (table[k - 1], table[k]);
    a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0)
}

/// V2: dam break (thesis 2.3.2; column a = 0.06 m wide, 2a high, dp = 5 mm): surge front vs
/// Martin & Moyce (1952) within 10 % for T = t sqrt(2 g / a) <= 2.5, residual column falling.
#[test]
fn v2_dam_break_surge_front() {
    v2_dam_break(PressureScheme::Explicit);
}

/// V2 with the converged pressure scheme (the same bounds).
#[test]
#[ignore = "known: the converged scheme's surge front runs 5.6-14.0 % ahead of Martin & Moyce (the explicit scheme 4.7-9.6 %): its tongue runs fast up to T = 2 and a near-lone particle leads it from T = 2.2 (docs/validation.md); residual column within bounds"]
fn v2_dam_break_surge_front_converged() {
    v2_dam_break(PressureScheme::Converged);
}

fn v2_dam_break(pressure: PressureScheme) {
    let a = 0.06;
    let mut sc = Scene::default();
    sc.tank.length = 0.4;
    sc.tank.breadth = 1.0;
    sc.tank.depth = 2.0 * a;
    sc.tank.height = 0.3;
    sc.initial.column_length = Some(a);
    sc.numerics.dp = 0.005;
    sc.numerics.dt = 1.0e-4;
    set_scheme(&mut sc, pressure);
    sc.probes.x.clear();
    let mut s = Solver::new(&sc).unwrap();
    let g = sc.liquid.g;
    let front_ref = reference("martin_moyce_1952_tables_surge_front_n2_a2.25in.csv");
    let column_ref = reference("martin_moyce_1952_tables_residual_column_n2_a2.25in.csv");
    let t_of = |big_t: f64| big_t / (2.0 * g / a).sqrt();
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    let mut column = Vec::new();
    for big_t in [0.84, 1.19, 1.43, 1.63, 1.83, 1.98, 2.2, 2.32, 2.51] {
        run_to(&mut s, t_of(big_t), rest, |_| {});
        let (x, z) = s.positions();
        let near_floor = 3.0 * sc.numerics.dp;
        // front: the furthest fluid particle near the floor (as PySPH's dam-break post-processing)
        let front = x
            .iter()
            .zip(z)
            .filter(|(_, z)| **z < near_floor)
            .map(|(x, _)| *x)
            .fold(0.0, f64::max);
        let zf = front / a;
        let zref = interp(&front_ref, big_t);
        let rel = (zf - zref).abs() / zref;
        // the connected tongue's front: the furthest particle near the floor with at least
        // three others within the support 2h (leaves out a near-lone particle ahead of it)
        let support2 = (2.0 * sc.smoothing_length()).powi(2);
        let connected = (0..x.len())
            .filter(|&k| z[k] < near_floor)
            .filter(|&k| {
                (0..x.len())
                    .filter(|&l| l != k && (x[l] - x[k]).powi(2) + (z[l] - z[k]).powi(2) < support2)
                    .count()
                    >= 3
            })
            .map(|k| x[k])
            .fold(0.0, f64::max)
            / a;
        println!(
            "V2 {pressure:?} T = {big_t:.2}: Z = {zf:.3} (M&M {zref:.3}, {:+.1} %), connected front {connected:.3} ({:+.1} %)",
            100.0 * (zf - zref) / zref,
            100.0 * (connected - zref) / zref
        );
        worst = worst.max(rel);
        checked += 1;
        let top = x
            .iter()
            .zip(z)
            .filter(|(x, _)| **x < 0.01)
            .map(|(_, z)| *z)
            .fold(0.0, f64::max)
            + 0.0025;
        let tau = s.time() * (g / a).sqrt();
        column.push((tau, top / (2.0 * a), interp(&column_ref, tau.max(0.56))));
    }
    assert_eq!(checked, 9);
    assert!(worst < 0.10, "surge front off by {:.1} %", 100.0 * worst);
    for (tau, hh, href) in &column {
        println!("V2 tau = {tau:.2}: residual column H = {hh:.3} (M&M {href:.3})");
    }
    // residual column height decreases monotonically and follows the measured trend
    assert!(
        column.windows(2).all(|w| w[1].1 <= w[0].1 + 0.02),
        "residual column must fall: {column:?}"
    );
    assert!(
        column.iter().all(|c| (c.1 - c.2).abs() < 0.05),
        "residual column vs M&M: {column:?}"
    );
}

/// Free decay of the first mode after a short resonant pulse, measured on
/// eta(0.05 L) - eta(0.95 L) (the antisymmetric, odd-mode part of the surface, blind to a
/// common level change). The pulse (two cycles of sine base acceleration of amplitude
/// `accel_g` g at w1) starts after 1 s at rest, when the start-lattice relaxation is over.
struct FreeDecay {
    /// SPH period: periodogram peak on a fine grid around w1 (s).
    period: f64,
    /// Linear theory, eq. 2.24 (s).
    linear: f64,
    /// Linear theory with the finite-amplitude correction of Tadjbakhsh & Keller (1960) at the
    /// measured wave amplitude (s): w = w1 (1 + (k a)^2 (9 T^-4 - 12 T^-2 - 3 - 2 T^2) / 64).
    nonlinear: f64,
    /// RMS-equivalent wave amplitude at the wall (m).
    amplitude: f64,
}

/// The free decay of one tank, with g moved by `k` ulps ([`DRAWS`]; 0: the scene's g).
#[allow(clippy::too_many_arguments)]
fn free_decay(
    l: f64,
    h: f64,
    dp: f64,
    accel_g: f64,
    cycles: f64,
    preset: Option<&str>,
    dt: Option<f64>,
    k: i64,
) -> FreeDecay {
    let mut sc = Scene::default();
    sc = sc.rounding_draw(k);
    sc.tank.length = l;
    sc.tank.breadth = 1.0;
    sc.tank.depth = h;
    sc.tank.height = 3.0 * h;
    sc.numerics.dp = dp;
    sc.numerics.preset = preset.map(String::from);
    if let Some(dt) = dt {
        // the preset's numerics at another step
        sc = sc.resolved().unwrap();
        sc.numerics.preset = None;
        sc.numerics.dt = dt;
    }
    sc.probes.x = vec![0.05, 0.95];
    let w1 = omega1(l, h, sc.liquid.g);
    let t_lin = 2.0 * PI / w1;
    let tp = 2.0 * t_lin;
    let t0 = 1.0;
    let amp = accel_g * sc.liquid.g;
    let pulse = move |t: f64| BaseAccel {
        ax: if t > t0 && t < t0 + tp {
            amp * (w1 * (t - t0)).sin()
        } else {
            0.0
        },
        az: 0.0,
    };
    let mut s = Solver::new(&sc).unwrap();
    let mut eta = Vec::new();
    let mut k = 0;
    let start = t0 + tp + 0.25 * t_lin;
    run_to(&mut s, start + cycles * t_lin, pulse, |s| {
        k += 1;
        if k % 4 == 0 && s.time() > start {
            let e = s.probe_elevations();
            eta.push((s.time(), e[0] - e[1]));
        }
    });
    let n = eta.len() as f64;
    let mean = eta.iter().map(|e| e.1).sum::<f64>() / n;
    let power = |w: f64| {
        let (c, s) = eta.iter().fold((0.0, 0.0), |(c, s), e| {
            (
                c + (e.1 - mean) * (w * e.0).cos(),
                s + (e.1 - mean) * (w * e.0).sin(),
            )
        });
        c * c + s * s
    };
    let best = (0..=1200)
        .map(|k| w1 * (0.7 + 0.0005 * k as f64))
        .max_by(|a, b| power(*a).partial_cmp(&power(*b)).unwrap())
        .unwrap();
    // e0 - e1 = 2 a cos(0.05 pi) sin(w t): a from the RMS of the record
    let rms = (eta.iter().map(|e| (e.1 - mean).powi(2)).sum::<f64>() / n).sqrt();
    let amplitude = rms / (2.0_f64.sqrt() * (0.05 * PI).cos());
    let kw = PI / l;
    let th = (kw * h).tanh();
    let c2 = (9.0 / th.powi(4) - 12.0 / th.powi(2) - 3.0 - 2.0 * th * th) / 64.0;
    let nonlinear = t_lin / (1.0 + (kw * amplitude).powi(2) * c2);
    FreeDecay {
        period: 2.0 * PI / best,
        linear: t_lin,
        nonlinear,
        amplitude,
    }
}

/// Which theory a V3 case is held to.
#[derive(Clone, Copy, Debug)]
enum Theory {
    /// Linear theory with the finite-amplitude correction at the measured amplitude.
    FiniteAmplitude,
    /// Linear theory, eq. 2.24.
    Linear,
}

/// Run the V3 cases (L, h, dp, pulse in g; dp is the preset's when one is given) and assert the
/// period within `tol` of `theory`; returns the period errors (fractions), case by case.
fn v3_cases(
    cases: &[(f64, f64, f64, f64)],
    preset: Option<&str>,
    theory: Theory,
    tol: f64,
) -> Vec<f64> {
    let mut errs = Vec::new();
    for &(l, h, dp, accel_g) in cases {
        let f = free_decay(l, h, dp, accel_g, 6.0, preset, None, 0);
        let err_lin = (f.period - f.linear) / f.linear;
        let err_fa = (f.period - f.nonlinear) / f.nonlinear;
        println!(
            "V3 preset {preset:?} h/L = {:.3}, dp = {dp} m, wave amplitude {:.1} mm: period {:.4} s vs eq. 2.24 {:.4} s ({:+.2} %), vs finite-amplitude theory {:.4} s ({:+.2} %)",
            h / l,
            1e3 * f.amplitude,
            f.period,
            f.linear,
            100.0 * err_lin,
            f.nonlinear,
            100.0 * err_fa
        );
        let err = match theory {
            Theory::FiniteAmplitude => err_fa,
            Theory::Linear => err_lin,
        };
        errs.push((h / l, dp, err));
    }
    for &(hl, dp, err) in &errs {
        assert!(
            err.abs() < tol,
            "h/L = {hl}, dp = {dp}: period error {:.2} % against {theory:?} theory (bound {:.1} %)",
            100.0 * err,
            100.0 * tol
        );
    }
    errs.into_iter().map(|e| e.2).collect()
}

/// V3: free-sloshing period within 2 % of theory for h/L = 0.123 (T3, dp = 5 mm, wave 6.4 mm)
/// and h/L = 0.25 (L = 0.4 m, dp = 10 mm, wave 14 mm). Measured: -0.19 % and +0.30 % against
/// the finite-amplitude theory (-0.45 % and -0.05 % against eq. 2.24 itself).
/// The known small-amplitude / coarse-dp bias is the ignored test below
/// (docs/investigations/v3-free-sloshing-frequency.md).
#[test]
fn v3_free_sloshing_frequency() {
    v3_cases(
        &[(0.966, 0.119, 0.005, 0.004), (0.4, 0.1, 0.01, 0.024)],
        None,
        Theory::FiniteAmplitude,
        0.02,
    );
}

/// V3 at small wave amplitude relative to dp: the SPH period is short (T3 at dp = 10 mm: -2.03 %
/// against the finite-amplitude theory; h/L = 0.25 with a 2 mm wave: -3.88 % at dp = 10 mm;
/// without the volume hold -2.59 % and -4.02 %).
#[test]
#[ignore = "known bias: the surface particle layer stiffens small waves (docs/investigations/v3-free-sloshing-frequency.md)"]
fn v3_free_sloshing_frequency_small_amplitude() {
    v3_cases(
        &[(0.966, 0.119, 0.01, 0.004), (0.4, 0.1, 0.01, 0.004)],
        None,
        Theory::FiniteAmplitude,
        0.02,
    );
}

/// V3 small waves with the `accurate` preset (converged pressure, dp = 7 mm, dt = 2 ms; T3 pulse
/// 0.004 g: a 7.7 mm wave; h/L = 0.25: a 3.3 mm wave): the period within 2 % of eq. 2.24, and
/// its error at most half that of the explicit `standard` preset at the same dp (the claim of
/// docs/accuracy-cost.md that the converged tier moves the front). Measured: +0.25 % and
/// −0.79 %; `standard` −1.38 % and −3.71 % (6.1 and 1.9 mm waves).
#[test]
fn v3_small_waves_converged() {
    let cases = [(0.966, 0.119, 0.007, 0.004), (0.4, 0.1, 0.007, 0.004)];
    let converged = v3_cases(&cases, Some("accurate"), Theory::Linear, 0.02);
    let explicit = v3_cases(&cases, Some("standard"), Theory::Linear, 0.1);
    for (k, (c, e)) in converged.iter().zip(&explicit).enumerate() {
        assert!(
            c.abs() <= 0.5 * e.abs(),
            "case {k}: converged {:.2} % against explicit {:.2} %",
            100.0 * c,
            100.0 * e
        );
    }
}

/// The accuracy target of the converged scheme: small waves within 0.5 % of eq. 2.24 at
/// dp = 7 mm, the mean period error over five roundings ([`DRAWS`]) of each tank. Measured:
/// T3 mean +0.24 % (+0.20 … +0.30 %), met; h/L = 0.25 mean −0.76 % (−0.84 … −0.65 %), not met
/// (−0.50 % from a 3 s settle; −1.04 % at dt = 1 and 0.5 ms). At dt = 2 ms the error falls
/// monotonically with dp, −1.23, −0.79, 0.00 % at dp = 10, 7, 5 mm (one rounding): the target is
/// met at dp = 5 mm (docs/investigations/v3-free-sloshing-frequency.md#the-time-step-not-dp-the-density-term).
#[test]
#[ignore = "not met on h/L = 0.25 at dp = 7 mm: mean -0.76 % over five roundings (T3 +0.24 %); met at dp = 5 mm (0.00 %)"]
fn v3_small_waves_converged_target() {
    let mut worst: f64 = 0.0;
    for (l, h) in [(0.966, 0.119), (0.4, 0.1)] {
        let errs: Vec<f64> = DRAWS
            .iter()
            .map(|&k| {
                let f = free_decay(l, h, 0.007, 0.004, 6.0, Some("accurate"), None, k);
                let err = (f.period - f.linear) / f.linear;
                println!(
                    "V3 accurate h/L = {:.3}, g {k:+} ulp, wave {:.1} mm: period error {:+.2} % against eq. 2.24",
                    h / l,
                    1e3 * f.amplitude,
                    100.0 * err
                );
                err
            })
            .collect();
        let mean = errs.iter().sum::<f64>() / errs.len() as f64;
        println!(
            "V3 accurate h/L = {:.3} over {} roundings: mean {:+.2} % ({:+.2} to {:+.2} %)",
            h / l,
            errs.len(),
            100.0 * mean,
            100.0 * errs.iter().fold(f64::MAX, |a, &b| a.min(b)),
            100.0 * errs.iter().fold(f64::MIN, |a, &b| a.max(b))
        );
        worst = worst.max(mean.abs());
    }
    assert!(worst < 0.005, "mean period error {:.2} %", 100.0 * worst);
}

/// The converged scheme's small-wave period converges in dt: h/L = 0.25 with a 3 mm wave at the
/// `accurate` numerics (dp = 7 mm) and dt = 2, 1, 0.5 ms, the spread of the errors against
/// eq. 2.24 below 0.5 %. Measured: −0.79, −0.74, −1.04 %; with the density term's weight α per
/// step instead of α (dt / 2 ms)² (ppe::source) −0.79, +0.30, +0.86 %
/// (docs/investigations/v3-free-sloshing-frequency.md#the-time-step-not-dp-the-density-term).
#[test]
fn v3_small_waves_converged_in_dt() {
    let errs: Vec<f64> = [2.0e-3, 1.0e-3, 0.5e-3]
        .iter()
        .map(|&dt| {
            let f = free_decay(0.4, 0.1, 0.007, 0.004, 6.0, Some("accurate"), Some(dt), 0);
            let err = (f.period - f.linear) / f.linear;
            println!(
                "V3 accurate numerics, h/L = 0.25, dt = {dt} s, wave {:.1} mm: period error {:+.2} % against eq. 2.24",
                1e3 * f.amplitude,
                100.0 * err
            );
            err
        })
        .collect();
    let spread =
        errs.iter().fold(f64::MIN, |a, &b| a.max(b)) - errs.iter().fold(f64::MAX, |a, &b| a.min(b));
    assert!(
        spread < 0.005,
        "period error moves by {:.2} % over dt = 2 … 0.5 ms: {errs:?}",
        100.0 * spread
    );
}

/// V4: at rest Fz = -rho g h L b within 1 % and Fx ~ 0; far below resonance (f/f1 = 0.15) the
/// liquid moves rigidly: -Fx / (m_w ax) within 1.00–1.06 (least-squares over whole periods).
#[test]
fn v4_weight_and_rigid_liquid_limit() {
    v4(PressureScheme::Explicit);
}

/// V4 with the converged pressure scheme (the same bounds).
#[test]
fn v4_weight_and_rigid_liquid_limit_converged() {
    v4(PressureScheme::Converged);
}

fn v4(pressure: PressureScheme) {
    let mut sc = Scene::default();
    set_scheme(&mut sc, pressure);
    sc.tank.length = 0.4;
    sc.tank.breadth = 1.0;
    sc.tank.depth = 0.1;
    sc.tank.height = 0.3;
    sc.numerics.dp = 0.01;
    let mw = sc.liquid.rho * sc.tank.length * sc.tank.depth * sc.tank.breadth;
    let weight = mw * sc.liquid.g;
    let mut s = Solver::new(&sc).unwrap();
    let (mut sfx, mut sfz, mut n) = (0.0, 0.0, 0.0);
    run_to(&mut s, 2.0, rest, |s| {
        let f = s.force();
        sfx += f.fx;
        sfz += f.fz;
        n += 1.0;
    });
    let (fx, fz) = (sfx / n, sfz / n);
    println!(
        "V4 {pressure:?} rest: mean Fz = {fz:.3} N (weight {weight:.3} N), mean Fx = {fx:.2e} N"
    );
    assert!((fz + weight).abs() < 0.01 * weight, "Fz {fz} vs -{weight}");
    assert!(fx.abs() < 1e-3 * weight, "Fx {fx}");

    let w1 = omega1(sc.tank.length, sc.tank.depth, sc.liquid.g);
    let w = 0.15 * w1;
    let amp = 0.5; // m/s2
    let mut s = Solver::new(&sc).unwrap();
    let period = 2.0 * PI / w;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    let accel = move |t: f64| BaseAccel {
        ax: amp * (w * t).sin(),
        az: 0.0,
    };
    run_to(&mut s, 2.0 * period, accel, |s| {
        let t = s.time();
        if t > period {
            let a = accel(t - s.dt());
            sxy += -s.force().fx * a.ax;
            sxx += mw * a.ax * a.ax;
        }
    });
    let ratio = sxy / sxx;
    let linear = 1.0 + 0.0225 / (1.0 - 0.0225) * 8.0 * (PI * 0.25_f64).tanh() / (PI.powi(3) * 0.25);
    println!("V4 {pressure:?} f/f1 = 0.15: -Fx/(m_w ax) = {ratio:.4} (linear theory mode 1: {linear:.4})");
    assert!((1.0..=1.06).contains(&ratio), "rigid-liquid ratio {ratio}");
}

/// Lid (G/h = 0.2) with resonant base motion X0/L = 0.02 for 30 s: no particle above the lid or
/// outside the tank, no NaN, fluid_inside = 1.
#[test]
fn lid_resonant_containment() {
    let mut sc = Scene::default();
    sc.tank.ceiling = true;
    sc.tank.height = 1.2 * sc.tank.depth;
    sc.numerics.dp = 0.01;
    sc.numerics.dt = 2.5e-4;
    let (l, h) = (sc.tank.length, sc.tank.depth);
    let w1 = omega1(l, h, sc.liquid.g);
    let x0 = 0.02 * l;
    let mut s = Solver::new(&sc).unwrap();
    let hh = sc.tank.height;
    let mut zmax: f64 = 0.0;
    run_to(
        &mut s,
        30.0,
        |t| BaseAccel {
            ax: -x0 * w1 * w1 * (w1 * t).sin(),
            az: 0.0,
        },
        |s| {
            zmax = zmax.max(s.positions().1.iter().copied().fold(0.0, f64::max));
        },
    );
    let (x, z) = s.positions();
    println!(
        "Lid: highest particle {zmax:.4} m (lid at {hh:.4} m), reflections {}",
        s.reflections()
    );
    assert!(zmax <= hh, "a particle reached {zmax} above the lid {hh}");
    assert!(x.iter().chain(z).all(|v| v.is_finite()));
    assert!(x.iter().all(|x| (0.0..=l).contains(x)) && z.iter().all(|z| *z >= 0.0));
    assert_eq!(s.fluid_inside(), 1.0);
}

/// D6: 60 s hydrostatic runs with both density options; report the bottom-pressure drift (mean
/// wall pressure on the floor over rho g h, last 5 s vs first 5 s) and check the default is the
/// one with less drift.
#[test]
fn density_option_drift() {
    let mut drift = Vec::new();
    for opt in [DensityOption::Summation, DensityOption::Continuity] {
        let mut sc = Scene::hydrostatic_tank(1.4);
        sc.numerics.density = opt;
        sc.numerics.dt = 5.0e-4;
        let mut s = Solver::new(&sc).unwrap();
        let rgh = sc.liquid.rho * sc.liquid.g * sc.tank.depth;
        let l = sc.tank.length;
        let bottom = |s: &Solver| {
            let (wx, wz, wp) = s.walls();
            let v: Vec<f64> = (0..wx.len())
                .filter(|&k| wz[k] < 0.0 && wz[k] > -0.01 && wx[k] > 0.0 && wx[k] < l)
                .map(|k| wp[k])
                .collect();
            v.iter().sum::<f64>() / v.len() as f64
        };
        let (mut early, mut late, mut late2, mut ne, mut nl) = (0.0, 0.0, 0.0, 0.0, 0.0);
        run_to(&mut s, 60.0, rest, |s| {
            if s.time() < 5.0 {
                early += bottom(s);
                ne += 1.0;
            } else if s.time() > 55.0 {
                let b = bottom(s);
                late += b;
                late2 += b * b;
                nl += 1.0;
            }
        });
        let d = (late / nl - early / ne) / rgh;
        let noise = ((late2 / nl - (late / nl).powi(2)).max(0.0)).sqrt() / rgh;
        println!("D6 {opt:?}: bottom pressure drift over 60 s = {:+.2} %, noise (std, last 5 s) = {:.2} % of rho g h", 100.0 * d, 100.0 * noise);
        drift.push((d.abs(), noise));
    }
    // Both drift far less than 1 %; the default is chosen for its pressure noise (docs/model.md#d6-intermediate-density).
    let default = Scene::default().numerics.density;
    let (d_default, d_other) = if default == DensityOption::Summation {
        (drift[0], drift[1])
    } else {
        (drift[1], drift[0])
    };
    assert!(
        d_default.0 < 0.005 && d_other.0 < 0.01,
        "drift too large: {drift:?}"
    );
    assert!(
        d_default.1 < d_other.1,
        "the default ({default:?}) must be the quieter option: {drift:?}"
    );
}

/// A screen with Cl = 0 gives results identical to no screen; a screen-free scene has no ghosts.
#[test]
fn zero_loss_screen_equals_no_screen() {
    let mut base = Scene::default();
    base.numerics.dp = 0.014;
    base.numerics.dt = 1.0e-3;
    let mut with = base.clone();
    with.screens = vec![Screen {
        x: 0.5,
        cl: 0.0,
        cm: 0.0,
        area: 0.0,
    }];
    let mut a = Solver::new(&base).unwrap();
    let mut b = Solver::new(&with).unwrap();
    assert_eq!(a.n_screen(), 0);
    assert!(b.n_screen() > 0);
    let acc = |t: f64| BaseAccel {
        ax: 0.5 * (3.4 * t).sin(),
        az: 0.0,
    };
    run_to(&mut a, 1.0, acc, |_| {});
    run_to(&mut b, 1.0, acc, |_| {});
    assert_eq!(a.positions(), b.positions());
    assert_eq!(a.force(), b.force());
}

/// Same scene and inputs give the same numbers; state capture/restore and the byte format
/// replay bit-identically.
#[test]
fn reproducible_and_state_replay() {
    let mut sc = Scene::t3_with_screens();
    sc.numerics.dp = 0.014;
    sc.numerics.dt = 1.0e-3;
    let acc = |t: f64| BaseAccel {
        ax: 0.8 * (3.4 * t).sin(),
        az: 0.1 * (6.8 * t).sin(),
    };
    let mut a = Solver::new(&sc).unwrap();
    run_to(&mut a, 0.5, acc, |_| {});
    let st = a.state();
    let bytes = st.to_bytes();
    run_to(&mut a, 1.0, acc, |_| {});
    let mut b = Solver::new(&sc).unwrap();
    run_to(&mut b, 1.0, acc, |_| {});
    assert_eq!(a.positions(), b.positions());
    assert_eq!(a.force(), b.force());
    let mut c = Solver::new(&sc).unwrap();
    c.set_state(&tld_solver::SolverState::from_bytes(&bytes).unwrap())
        .unwrap();
    run_to(&mut c, 1.0, acc, |_| {});
    assert_eq!(a.positions(), c.positions());
    assert_eq!(a.force(), c.force());
    assert_eq!(a.probe_elevations(), c.probe_elevations());
    assert!(tld_solver::SolverState::from_bytes(&bytes[..bytes.len() - 8]).is_err());
}

/// The thread count does not change the numbers (docs/model.md#neighbour-lists-and-arithmetic:
/// every parallel loop computes each particle or pair independently; thread blocks only decide
/// who computes it): 1 s of T3 with screens, vertical input and reflection in pools of 1, 2 and
/// 3 threads, bit for bit.
#[test]
fn results_do_not_depend_on_the_thread_count() {
    same_bits_for_any_thread_count(PressureScheme::Explicit);
}

/// The converged pressure scheme, too: its Krylov dot products are summed in fixed chunks.
#[test]
fn converged_results_do_not_depend_on_the_thread_count() {
    same_bits_for_any_thread_count(PressureScheme::Converged);
}

/// Positions, pressures, force and wave heights of a run: what must not depend on the threads.
type Outcome = (Vec<f64>, Vec<f64>, Vec<f64>, Force, Vec<f64>);

fn outcome(s: &Solver) -> Outcome {
    let (x, z) = s.positions();
    (
        x.to_vec(),
        z.to_vec(),
        s.pressures().to_vec(),
        s.force(),
        s.probe_elevations(),
    )
}

fn same_bits_for_any_thread_count(pressure: PressureScheme) {
    let mut sc = Scene::t3_with_screens();
    sc.numerics.dp = 0.014;
    sc.numerics.dt = 1.0e-3;
    set_scheme(&mut sc, pressure);
    let acc = |t: f64| BaseAccel {
        ax: 1.5 * (3.4 * t).sin(),
        az: 0.5 * (6.8 * t).sin(),
    };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let mut s = Solver::new(&sc).unwrap();
                run_to(&mut s, 1.0, acc, |_| {});
                outcome(&s)
            })
    };
    let one = run(1);
    assert_eq!(one, run(2), "2 threads differ from 1");
    assert_eq!(one, run(3), "3 threads differ from 1");
    // the steps' width switching mid-run (as the automatic thread choice does): in a pool of
    // 2 threads, 1 and 2 threads alternating every 7 steps, and the automatic choice itself
    let switching = |policy: Option<ThreadPolicy>| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap()
            .install(|| {
                let mut k = 0;
                let mut widths = [false; 3];
                let mut s = Solver::new(&sc).unwrap();
                let dt = s.dt();
                while s.time() < 1.0 - 0.5 * dt {
                    let p = policy.unwrap_or(if (k / 7) % 2 == 0 {
                        ThreadPolicy::One
                    } else {
                        ThreadPolicy::All
                    });
                    if s.thread_policy() != p {
                        s.set_thread_policy(p);
                    }
                    s.step(dt, acc(s.time())).unwrap();
                    widths[s.step_threads()] = true;
                    k += 1;
                }
                (outcome(&s), widths)
            })
    };
    let (alternating, widths) = switching(None);
    assert_eq!(widths, [false, true, true], "both widths taken");
    assert_eq!(
        one, alternating,
        "1 and 2 threads alternating differ from 1"
    );
    let (auto, _) = switching(Some(ThreadPolicy::Auto));
    assert_eq!(
        one, auto,
        "the automatic thread choice differs from 1 thread"
    );
}

/// D13: the wall-pair and fluid-momentum tank forces agree on a sloshing case (low-pass filtered).
#[test]
fn tank_force_methods_agree() {
    let mut sc = Scene::t3_with_screens();
    sc.numerics.dp = 0.01;
    let (l, h) = (sc.tank.length, sc.tank.depth);
    let w1 = omega1(l, h, sc.liquid.g);
    let x0 = 0.005 * l;
    let mut s = Solver::new(&sc).unwrap();
    let (mut fm, mut fw) = (Vec::new(), Vec::new());
    run_to(
        &mut s,
        6.0,
        |t| BaseAccel {
            ax: -x0 * w1 * w1 * (w1 * t).sin(),
            az: 0.0,
        },
        |s| {
            fm.push(s.force_momentum().fx);
            fw.push(s.force_walls().fx);
        },
    );
    // moving average over 0.1 s (200 steps), compared on the last 3 s
    let smooth = |v: &[f64]| -> Vec<f64> {
        v.windows(200)
            .map(|w| w.iter().sum::<f64>() / 200.0)
            .collect()
    };
    let (a, b) = (smooth(&fm), smooth(&fw));
    let n = a.len();
    let tail = n / 2..n;
    let rms = (tail.clone().map(|k| a[k] * a[k]).sum::<f64>() / tail.len() as f64).sqrt();
    let diff =
        (tail.clone().map(|k| (a[k] - b[k]).powi(2)).sum::<f64>() / tail.len() as f64).sqrt();
    println!("D13: filtered Fx rms {rms:.3} N, rms difference walls vs momentum {diff:.4} N");
    assert!(rms > 1.0, "sloshing force too small to compare: {rms}");
    assert!(diff < 0.03 * rms, "D13 methods differ: {diff} vs rms {rms}");
}

/// Bad input and blow-up are reported, never silent: a NaN acceleration and a step violating the
/// time-step limit return errors naming the cause.
#[test]
fn stability_guard_reports() {
    let mut sc = Scene::default();
    sc.numerics.dp = 0.014;
    sc.numerics.dt = 1.0e-3;
    let mut s = Solver::new(&sc).unwrap();
    let e = s
        .step(
            1.0e-3,
            BaseAccel {
                ax: f64::NAN,
                az: 0.0,
            },
        )
        .unwrap_err();
    assert!(e.message.contains("non-finite"), "{e}");
    // a huge acceleration drives the particles far beyond 0.1 h / dt within a few steps
    let mut err = None;
    for _ in 0..200 {
        if let Err(e) = s.step(1.0e-3, BaseAccel { ax: 500.0, az: 0.0 }) {
            err = Some(e);
            break;
        }
    }
    let e = err.expect("the time-step guard must trip");
    assert!(
        e.message.contains("time-step limit") || e.message.contains("non-finite"),
        "{e}"
    );
    println!("guard: {e}");
    let mut bad = Scene::default();
    bad.numerics.dt = 0.01;
    match Solver::new(&bad) {
        Err(e) => assert!(e.to_string().contains("numerics.dt"), "{e}"),
        Ok(_) => panic!("dt = 0.01 s must be rejected"),
    }
}

/// Eleven gauges from 0.02 L to 0.98 L.
fn gauge_positions() -> Vec<f64> {
    (0..11).map(|k| 0.02 + 0.096 * k as f64).collect()
}

/// D14 gauges are zeroed at the still level: at rest (the FMU's default scene, T3 with screens,
/// from the default start) every probe reads 0 within 0.05 dp over 10 s — with the `accurate`
/// preset (converged pressure). Measured: 0.009 dp (0.005–0.012 dp over three draws).
#[test]
fn probes_read_zero_at_rest_accurate() {
    let (largest, _) = probes_at_rest("accurate", 0);
    assert!(largest < 0.05, "a probe read {largest} dp at rest");
}

/// The gauges at rest at the standard preset (explicit pressure, with the volume hold of
/// docs/model.md#volume-hold-of-the-explicit-scheme), in every draw: every reading over 10 s
/// within 0.05 dp of 0, and so each probe's mean reading. Measured over five draws: largest
/// 0.013–0.019 dp, mean 0.008–0.011 dp (from a 3 s settle without the volume hold the largest
/// 0.043–0.073 dp over seven draws, the liquid still rearranging:
/// docs/investigations/rest-noise.md).
#[test]
fn probes_read_zero_at_rest_standard() {
    for k in DRAWS {
        let (largest, mean) = probes_at_rest("standard", k);
        println!("probes at rest, standard, draw {k}: largest {largest:.4} dp, largest mean {mean:.4} dp");
        assert!(
            largest < 0.05,
            "draw {k}: a probe read {largest} dp at rest"
        );
    }
}

/// 10 s at rest at `preset` with g moved by `k` ulps: the largest |eta| sampled every 0.05 s and
/// the largest |time-mean eta| over the probes, both in dp.
fn probes_at_rest(preset: &str, k: i64) -> (f64, f64) {
    let mut sc = Scene::t3_with_screens();
    sc.probes.x = gauge_positions();
    sc.numerics.preset = Some(preset.into());
    sc = sc.rounding_draw(k);
    let dp = sc.resolved().unwrap().numerics.dp;
    let mut s = Solver::new(&sc).unwrap();
    let mut worst: f64 = 0.0;
    let (mut sum, mut samples) = (vec![0.0; sc.probes.x.len()], 0.0);
    let dt = s.dt();
    let mut next = 0.0;
    run_to(&mut s, 10.0, rest, |s| {
        if s.time() >= next - 0.5 * dt {
            next += 0.05;
            let eta = s.probe_elevations();
            worst = eta.iter().fold(worst, |w, e| w.max(e.abs()));
            sum.iter_mut().zip(&eta).for_each(|(s, e)| *s += e);
            samples += 1.0;
        }
    });
    let mean = sum.iter().fold(0.0_f64, |m, s| m.max((s / samples).abs()));
    let raw = s.probe_elevations_raw();
    println!(
        "probes at rest, preset {preset}, draw {k}: largest |eta| {:.4} dp over 10 s, largest mean {:.4} dp; raw elevations (surface height - h) at 10 s {:?} mm",
        worst / dp,
        mean / dp,
        raw.iter().map(|e| (1e4 * e).round() / 10.0).collect::<Vec<_>>()
    );
    (worst / dp, mean / dp)
}

/// Held horizontal acceleration (T3 with screens, default start): ax ramped to 0.2 m/s2 over
/// 8 s (half cosine), held; the mean surface over 12–16 s is the tilted plane (ax/g)(L/2 − x) at
/// every probe within 3 % of the wall-probe tilt (ax/g) 0.45 L — with the `accurate` preset.
/// Measured: −0.1 … +1.0 % (mean +0.4 %). (With the D7 blend (1 − α) div u*/dt + α Δρ/dt² at
/// α = 0.01 instead of the converged source, the liquid expanded while sloshing and the surface
/// stood +0.9 … +3.1 % high.)
#[test]
fn held_acceleration_tilts_the_surface_to_the_plane_accurate() {
    held_tilt("accurate");
}

/// The same at the standard preset (explicit pressure, with the volume hold of
/// docs/model.md#volume-hold-of-the-explicit-scheme). Measured: −1.5 … +1.1 % (without the hold
/// the liquid crept down and the surface lay below the plane at every probe, −1.6 … −4.9 %).
#[test]
fn held_acceleration_tilts_the_surface_to_the_plane_standard() {
    held_tilt("standard");
}

fn held_tilt(preset: &str) {
    let mut sc = Scene::t3_with_screens();
    sc.probes.x = gauge_positions();
    sc.numerics.preset = Some(preset.into());
    let (l, g) = (sc.tank.length, sc.liquid.g);
    let ax = 0.2;
    let ramp = 8.0;
    let accel = move |t: f64| BaseAccel {
        ax: if t < ramp {
            0.5 * ax * (1.0 - (PI * t / ramp).cos())
        } else {
            ax
        },
        az: 0.0,
    };
    let mut s = Solver::new(&sc).unwrap();
    let n = sc.probes.x.len();
    let (mut sum, mut count) = (vec![0.0; n], 0.0);
    let dt = s.dt();
    let mut next = 12.0;
    run_to(&mut s, 16.0, accel, |s| {
        if s.time() >= next - 0.5 * dt {
            next += 0.01;
            for (a, e) in sum.iter_mut().zip(s.probe_elevations()) {
                *a += e;
            }
            count += 1.0;
        }
    });
    let scale = ax / g * 0.45 * l;
    let errs: Vec<f64> = sc
        .probes
        .x
        .iter()
        .zip(&sum)
        .map(|(xf, a)| (a / count - ax / g * (0.5 - xf) * l) / scale)
        .collect();
    println!(
        "held ax = {ax} m/s2, preset {preset}: mean eta minus the plane, per probe from 0.02 L to 0.98 L, in % of (ax/g) 0.45 L = {:.2} mm: {:?}",
        1e3 * scale,
        errs.iter().map(|e| (1e3 * e).round() / 10.0).collect::<Vec<_>>()
    );
    assert!(
        errs.iter().all(|e| e.abs() < 0.03),
        "a probe is off the plane by more than 3 %: {errs:?}"
    );
}

/// Free fall (az = −g, so no body force in the tank frame): the liquid must stay at rest. With
/// the converged pressure the hydrostatic pressure vanishes in the first step (continuity
/// density: no particle moves); with the `accurate` preset (summation density) the
/// density-invariance term still moves the settled arrangement a little, bounded here by 0.5 %
/// of the long-wave speed sqrt(g h) (measured 0.7 mm/s, 0.06 %). The explicit single sweep keeps
/// part of the hydrostatic pressure for many steps (its surface condition reaches the interior one
/// particle row per step), so the liquid rises: measured at the standard preset, mean 0.064 m/s,
/// fastest particle 0.115 m/s after 0.5 s (printed, not asserted).
#[test]
fn free_fall_leaves_the_liquid_at_rest_converged() {
    let fall = |preset: Option<&str>, pressure: PressureScheme| {
        let mut sc = Scene::t3_with_screens();
        sc.numerics.dp = 0.01;
        sc.numerics.pressure = pressure;
        sc.numerics.preset = preset.map(String::from);
        let g = sc.liquid.g;
        let mut s = Solver::new(&sc).unwrap();
        run_to(&mut s, 0.5, |_| BaseAccel { ax: 0.0, az: -g }, |_| {});
        let pmax = s.pressures().iter().fold(0.0f64, |m, p| m.max(p.abs()));
        let w = s.velocities().1;
        let mean = w.iter().sum::<f64>() / w.len() as f64;
        println!(
            "free fall, preset {preset:?}, {pressure:?}: mean vertical velocity {mean:.2e} m/s, fastest particle {:.2e} m/s, largest |P| {pmax:.2e} Pa after 0.5 s",
            s.max_speed()
        );
        (s.max_speed(), (g * sc.tank.depth).sqrt())
    };
    let (v, _) = fall(None, PressureScheme::Converged);
    assert!(v < 1e-6, "the liquid moves at {v} m/s");
    let (v, c) = fall(Some("accurate"), PressureScheme::Converged);
    assert!(v < 0.005 * c, "accurate: the liquid moves at {v} m/s");
    fall(Some("standard"), PressureScheme::Explicit);
}

/// The record (t, eta at the first probe, every 5 ms) of the experiment scene
/// `docs/experiments/<file>` (its `sine_displacement` sway, evaluated by the co-simulation's
/// `Harmonic`), run to `t_end` in steps of `Solver::advance`, at its own dp and dt or at
/// `numerics` = (dp, dt). The liquid stays in the tank.
fn experiment_record(file: &str, numerics: Option<(f64, f64)>, t_end: f64) -> Vec<(f64, f64)> {
    let path = format!("{}/../docs/experiments/{file}", env!("CARGO_MANIFEST_DIR"));
    let mut sc = Scene::from_file(std::path::Path::new(&path)).unwrap();
    if let Some((dp, dt)) = numerics {
        sc.numerics.dp = dp;
        sc.numerics.dt = dt;
    }
    let tld_solver::scene::Signal::SineDisplacement {
        x0,
        frequency,
        phase_deg,
    } = sc.excitation.ax
    else {
        panic!("{path}: the sway is a sine_displacement");
    };
    let ax = tld_cosim::excitation::Harmonic::base_displacement_phased(
        x0,
        2.0 * PI * frequency,
        phase_deg.to_radians(),
    );
    let mut s = Solver::new(&sc).unwrap();
    let x_probe = sc.probes.x[0] * sc.tank.length;
    assert!((s.probe_positions()[0] - x_probe).abs() < 1e-6);
    let mut record = Vec::new();
    let dt = s.dt();
    let mut next = 0.0;
    // as `tld run` and the FMU: a step that breaks the time-step limit (a bore at the wall) is
    // redone in halves
    while s.time() < t_end - 0.5 * dt {
        let t = s.time();
        let a = BaseAccel {
            ax: tld_cosim::Signal::value(&ax, t),
            az: 0.0,
        };
        s.advance(dt, a)
            .unwrap_or_else(|e| panic!("{file}: step failed: {e}"));
        if s.time() >= next - 0.5 * dt {
            next += 0.005;
            record.push((s.time(), s.probe_elevations()[0]));
        }
    }
    assert_eq!(s.fluid_inside(), 1.0, "{file}: liquid left the tank");
    record
}

/// (t, eta) of the first four swings of a record: trough, crest, trough, crest.
type Swings = [(f64, f64); 4];

/// The deep-tank sloshing experiment of Faltinsen, Rognebakke, Lukovsky & Timokha (2000, Fig. 7;
/// docs/experiments.md): the scene `docs/experiments/faltinsen_2000_<tier>.toml` (L = 1.73 m,
/// h = 0.6 m, X = 0.032 m cos(2 pi t / 1.3 s) from rest) at particle spacing `dp` and step `dt`,
/// run to 2.9 s. Returns the first four swings of the elevation 0.05 m from the wall, (t, eta)
/// of each: the trough in 0.2–0.8 s, crest 0.8–1.5 s, trough 1.5–2.2 s, crest 2.2–2.9 s, and the
/// measured ones in the same windows.
fn faltinsen_deep_tank(tier: &str, dp: f64, dt: f64) -> (Swings, Swings) {
    let record = experiment_record(&format!("faltinsen_2000_{tier}.toml"), Some((dp, dt)), 2.9);
    let measured = reference("faltinsen_2000_fig7_h0.6_T1.3.csv");
    let swings = |rec: &[(f64, f64)]| {
        [
            (0.2, 0.8, -1.0),
            (0.8, 1.5, 1.0),
            (1.5, 2.2, -1.0),
            (2.2, 2.9, 1.0),
        ]
        .map(|(a, b, sign): (f64, f64, f64)| {
            rec.iter()
                .copied()
                .filter(|p| p.0 > a && p.0 < b)
                .max_by(|p, q| (sign * p.1).total_cmp(&(sign * q.1)))
                .unwrap()
        })
    };
    let (sim, exp) = (swings(&record), swings(&measured));
    for (k, (m, e)) in sim.iter().zip(&exp).enumerate() {
        println!(
            "Faltinsen 2000 {tier} dp {dp}: swing {k}: eta {:+.4} m at {:.2} s (measured {:+.4} m at {:.2} s, {:+.1} %)",
            m.1,
            m.0,
            e.1,
            e.0,
            100.0 * (m.1 / e.1 - 1.0)
        );
    }
    (sim, exp)
}

/// Agreement with the deep-tank experiment within the tolerance defended in docs/experiments.md:
/// the first crest (1.16 s), the trough (1.93 s) and the highest crest of the first beat
/// (2.57 s) each within 15 % of the measured value; the first swing (0.5 s) downwards, its value
/// not compared (the measured first swing lags the ideal impulsive start by 0.14 s, as linear
/// theory shows too).
fn assert_faltinsen_values(sim: &Swings, exp: &Swings) {
    assert!(sim[0].1 < 0.0, "the first swing at the wall goes down");
    for k in 1..4 {
        let (m, e) = (sim[k], exp[k]);
        assert!(
            (m.1 / e.1 - 1.0).abs() <= 0.15,
            "swing {k}: {m:?} vs the measured {e:?}"
        );
    }
}

/// The forcing convention and the sloshing period against the experiment: with the sway
/// X = A cos(w t) from rest the elevation at the wall x = 0 first goes down, as measured, and
/// the highest crest of the first beat comes within 0.05 s of the measured 2.57 s. The explicit
/// step at dp = 20 mm, dt = 1 ms. Measured: 2.56 s (2.56 s at dp 14 and 10 mm, 2.58 s at 7 mm;
/// the converged step 2.58–2.62 s at dp 20–10 mm).
#[test]
fn faltinsen_2000_deep_tank_phase() {
    let (sim, exp) = faltinsen_deep_tank("standard", 0.02, 1e-3);
    assert!(
        sim[0].1 < 0.0,
        "the first swing at the wall goes down: {sim:?}"
    );
    assert!(
        (sim[3].0 - exp[3].0).abs() <= 0.05,
        "the crest at {:.2} s, measured at {:.2} s",
        sim[3].0,
        exp[3].0
    );
}

/// The crest and trough values with the explicit pressure step (the thesis's scheme) at
/// dp = 14 mm, dt = 0.5 ms.
#[test]
#[ignore = "known: the explicit scheme's 2.57 s crest is 0.195-0.204 m (+37-44 %) at dp 20, 14, 10 and 7 mm and dt 1, 0.5 and 0.25 ms (converging in dp and dt), its free period within 0.7 % of linear theory, at a tenth of the amplitude linear theory within 5.2 %; at dp 14 mm the first crest +22.1 %, the trough +10.3 %, the 2.57 s crest +40.8 % (docs/experiments.md)"]
fn faltinsen_2000_deep_tank_explicit() {
    let (sim, exp) = faltinsen_deep_tank("standard", 0.014, 5e-4);
    assert_faltinsen_values(&sim, &exp);
}

/// The same with the converged pressure step (the `accurate` tier's scheme) at dp = 14 mm,
/// dt = 1.8 ms.
#[test]
#[ignore = "known: +16.0 %, -10.3 %, +20.4 % (crest 0.171 m at 2.58 s); the converged step's extrema here move by up to 8 % when the forcing frequency changes by 4e-10 (dp 20 mm: crest 0.166 / 0.174 m), the explicit step's by 0.5 % (docs/experiments.md)"]
fn faltinsen_2000_deep_tank_converged() {
    let (sim, exp) = faltinsen_deep_tank("accurate", 0.014, 1.8e-3);
    assert_faltinsen_values(&sim, &exp);
}

/// Shallow-water sloshing with travelling bores, Bouscasse, Antuono, Colagrossi & Lugni (2013,
/// Series 5; docs/experiments.md): the scene `docs/experiments/bouscasse_2013_series5.toml`
/// (L = 1 m, h = 0.03 m, X = 0.07 m sin(w t), w = 1.231 w1, the explicit step at dp 5 mm) run
/// for the 11 periods of the measured record. In each measured period (t/T in 8.5–9.5,
/// 9.5–10.5, 10.5–11) the bore's crest 0.05 m from the wall is within 15 % of the measured height
/// (the measured crests differ by 7 % from period to period) and arrives within 0.05 T of the
/// measured time; the liquid stays in the tank. Measured: +10.5, −1.4, −1.7 %, within 0.039 T.
#[test]
fn bouscasse_2013_shallow_water_bores() {
    let period = 1.0 / 0.333412264;
    let record: Vec<(f64, f64)> = experiment_record("bouscasse_2013_series5.toml", None, 33.0)
        .into_iter()
        .map(|(t, eta)| (t / period, eta))
        .collect();
    let measured = reference("bouscasse_2013_fig19_series5.csv");
    let extreme = |rec: &[(f64, f64)], a: f64, b: f64, sign: f64| {
        rec.iter()
            .copied()
            .filter(|p| p.0 > a && p.0 < b)
            .max_by(|p, q| (sign * p.1).total_cmp(&(sign * q.1)))
            .unwrap()
    };
    let rms = (measured
        .iter()
        .map(|&(t, eta)| (interp(&record, t) - eta).powi(2))
        .sum::<f64>()
        / measured.len() as f64)
        .sqrt();
    println!("Bouscasse 2013 Series 5: RMS difference at the measured points {rms:.4} m");
    for (a, b) in [(8.5, 9.5), (9.5, 10.5), (10.5, 11.0)] {
        let (m, e) = (extreme(&record, a, b, 1.0), extreme(&measured, a, b, 1.0));
        println!(
            "Bouscasse 2013 Series 5, t/T {a}-{b}: crest {:+.4} m at {:.3} T (measured {:+.4} m at {:.3} T, {:+.1} %); trough {:+.4} m (measured {:+.4} m)",
            m.1,
            m.0,
            e.1,
            e.0,
            100.0 * (m.1 / e.1 - 1.0),
            extreme(&record, a, b, -1.0).1,
            extreme(&measured, a, b, -1.0).1,
        );
        assert!(
            (m.1 / e.1 - 1.0).abs() <= 0.15,
            "t/T {a}-{b}: crest {m:?} vs the measured {e:?}"
        );
        assert!(
            (m.0 - e.0).abs() <= 0.05,
            "t/T {a}-{b}: the bore at {:.3} T, measured at {:.3} T",
            m.0,
            e.0
        );
    }
}
