//! V5/V6 tests of the sweep: short, coarse runs (dp = 0.01 m, dt = 1e-3 s, the `draft`
//! preset). The Cl = 0 ≡ no-screen test lives in `solver/tests/validation.rs`.

use super::*;
use tld_solver::Solver;

/// T3 with screens at 0.4 L / 0.6 L (Cl = 2.16), draft resolution.
fn t3_draft(shepard: bool) -> Scene {
    let mut s = Scene::t3_with_screens();
    s.numerics.dp = 0.01;
    s.numerics.dt = 1.0e-3;
    s.screen_options.shepard = shepard;
    s
}

/// eq. 2.28 of a curve against itself is 0, against a scaled copy the scale error.
#[test]
fn compare_curves() {
    let tank = tank_model(&Scene::t3_with_screens());
    let a = mech_table(
        &tank,
        0.005 * tank.l,
        &tld_cosim::excitation::frequency_grid(0.8, 1.2, 21),
        1,
    );
    let mut b = Table {
        header: a.header.clone(),
        rows: a.rows.clone(),
    };
    assert!(compare(&a, &a)
        .unwrap()
        .iter()
        .all(|(_, e, n)| *e == 0.0 && *n == 21));
    for r in &mut b.rows {
        for v in &mut r[2..] {
            *v *= 1.1;
        }
    }
    for (name, e, _) in compare(&a, &b).unwrap() {
        assert!((e - 0.1 / 1.1).abs() < 1e-9, "{name}: {e}");
    }
}

/// Vertex (x, y) of the parabola through three points.
fn vertex(p: [(f64, f64); 3]) -> (f64, f64) {
    let [(x0, y0), (x1, y1), (x2, y2)] = p;
    let d = (x0 - x1) * (x0 - x2) * (x1 - x2);
    let a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / d;
    let b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / d;
    let c = y0 - a * x0 * x0 - b * x0;
    let xv = -b / (2.0 * a);
    (xv, a * xv * xv + b * xv + c)
}

/// V5, small amplitude (T3, X0/L = 0.0025, screens 0.4/0.6, Cl = 2.16): SPH resonance frequency
/// within 3 % and peak normalised sloshing force within 15 % of the equivalent mechanical model
/// (eq. 6.29, ζ = ζ_w + ζ_eq(X)). SPH: β = 0.98, 1.02, 1.06 (bracketing both peaks: a first run
/// with 0.96/1.00/1.04 put the SPH vertex at the edge, β = 1.039), 30 s each (average over the last 40 %,
/// ~5 cycles), peak and its β from the parabola through the three half peak-to-peak amplitudes.
#[test]
fn v5_small_amplitude_resonance_vs_mechanical_model() {
    let scene = t3_draft(false);
    let tank = tank_model(&scene);
    let x0 = 0.0025 * tank.l;
    let betas = [0.98, 1.02, 1.06];
    let opt = PointOptions {
        x0,
        duration: 30.0,
        lowpass: Some(5.0),
        steady: 0.4,
        ..Default::default()
    };
    let res = sweep(&scene, &betas, &opt, false).unwrap();
    let amp: Vec<(f64, f64)> = res
        .iter()
        .map(|r| (r.beta, 0.5 * (r.point.slosh_max - r.point.slosh_min)))
        .collect();
    for r in &res {
        println!(
            "V5 SPH beta {:.3}: Fs/(mw w2 X0) {:+.3} / {:+.3}, eta/h {:+.4} / {:+.4}, wall {:.1} s",
            r.beta,
            r.point.slosh_max,
            r.point.slosh_min,
            r.point.eta_max / r.depth,
            r.point.eta_min / r.depth,
            r.wall
        );
    }
    let (b_sph, f_sph) = vertex([amp[0], amp[1], amp[2]]);
    let dense: Vec<f64> = (0..=2000).map(|k| 0.8 + 0.4 * k as f64 / 2000.0).collect();
    let mech = tank.sweep(x0, &dense, 1, true);
    let best = mech
        .iter()
        .max_by(|a, b| a.sloshing_norm().total_cmp(&b.sloshing_norm()))
        .unwrap();
    let (b_mech, f_mech) = (best.omega / tank.omega(1), best.sloshing_norm());
    let mech_at: Vec<f64> = tank
        .sweep(x0, &betas, 1, true)
        .iter()
        .map(|p| p.sloshing_norm())
        .collect();
    println!("V5 mechanical model at the SPH betas: {mech_at:.3?}");
    println!("V5 resonance: SPH beta {b_sph:.4} (peak Fs {f_sph:.3}) vs mechanical model beta {b_mech:.4} (peak Fs {f_mech:.3}): frequency {:+.2} %, peak {:+.1} %", 100.0 * (b_sph / b_mech - 1.0), 100.0 * (f_sph / f_mech - 1.0));
    assert!(res.iter().all(|r| r.fluid_inside_min == 1.0));
    assert!(
        (b_sph / b_mech - 1.0).abs() < 0.03,
        "resonance beta SPH {b_sph:.4} vs mech {b_mech:.4}"
    );
    assert!(
        (f_sph / f_mech - 1.0).abs() < 0.15,
        "peak sloshing force SPH {f_sph:.3} vs mech {f_mech:.3}"
    );
}

/// Free decay: `(per-cycle amplitudes a_k, mean period)` of the antisymmetric wave height
/// `(η(0.05 L) − η(0.95 L))/(2 cos(0.05π))` (the mode-1 wall amplitude) after 3 resonant cycles of
/// X0/L = 0.005. The period is the mean spacing of the up-crossings; `a_k` is the first-harmonic
/// (Fourier) amplitude over the k-th period from the first up-crossing — robust to the probe noise
/// that spoils single peaks at dp = 0.01 m.
pub(super) fn free_decay(scene: &Scene) -> (Vec<f64>, f64) {
    let mut s = Solver::new(scene).unwrap();
    let w1 = omega1(scene);
    let x0 = 0.005 * scene.tank.length;
    let t_force = 3.0 * 2.0 * PI / w1;
    let t_end = t_force + 7.5 * 2.0 * PI / w1;
    let l = scene.tank.length;
    let scale = 1.0 / (2.0 * (0.05 * PI).cos());
    let dt = s.dt();
    let base = Harmonic::base_displacement(x0, w1);
    let mut rec = Vec::new();
    while s.time() < t_end {
        let t = s.time();
        let ax = if t < t_force { base.value(t) } else { 0.0 };
        s.step(dt, BaseAccel { ax, az: 0.0 }).unwrap();
        if s.time() > t_force + 0.25 * 2.0 * PI / w1 && s.steps().is_multiple_of(10) {
            rec.push((
                s.time(),
                scale * (s.elevation_at(0.05 * l) - s.elevation_at(0.95 * l)),
            ));
        }
    }
    let fs = 1.0 / (10.0 * dt);
    let y = post::lowpass(&rec.iter().map(|r| r.1).collect::<Vec<_>>(), fs, 3.0);
    let ups: Vec<f64> = (1..y.len())
        .filter(|&i| y[i - 1] < 0.0 && y[i] >= 0.0)
        .map(|i| rec[i - 1].0 + (rec[i].0 - rec[i - 1].0) * -y[i - 1] / (y[i] - y[i - 1]))
        .collect();
    let period = (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64;
    let w = 2.0 * PI / period;
    let mut amps = Vec::new();
    let mut k = 0.0;
    loop {
        let (ta, tb) = (ups[0] + k * period, ups[0] + (k + 1.0) * period);
        if tb > rec[rec.len() - 1].0 {
            break;
        }
        let (mut c, mut sn, mut n) = (0.0, 0.0, 0.0);
        for (r, yi) in rec.iter().zip(&y) {
            if r.0 >= ta && r.0 < tb {
                c += yi * (w * r.0).cos();
                sn += yi * (w * r.0).sin();
                n += 1.0;
            }
        }
        amps.push(2.0 * (c * c + sn * sn).sqrt() / n);
        k += 1.0;
    }
    (amps, period)
}

/// Mean mode-1 damping ratio over a decay from `amps[0]` to `amps[N]` (N cycles):
/// `ζ̄ = ln(a_0/a_N)/(2π N)`.
pub(super) fn mean_zeta(amps: &[f64]) -> f64 {
    let n = (amps.len() - 1) as f64;
    (amps[0] / amps[amps.len() - 1]).ln() / (2.0 * PI * n)
}

/// The same mean damping predicted by the mechanical model: integrate `da/dt = −ζ(a) ω1 a` with
/// `ζ(a) = ζ_w + ζ_eq(X = a/Γ_1)` (docs/model.md; ζ_eq only if `screens`) from `a0` over
/// `n` periods.
pub(super) fn mean_zeta_predicted(tank: &RectTank, a0: f64, n: usize, screens: bool) -> f64 {
    let w = tank.omega(1);
    let steps = 2000 * n;
    let h = n as f64 * 2.0 * PI / w / steps as f64;
    let mut a = a0;
    for _ in 0..steps {
        let z = tank.zeta_w(1)
            + if screens {
                tank.zeta_eq_sin(a / tank.participation(1))
            } else {
                0.0
            };
        a -= h * z * w * a;
    }
    (a0 / a).ln() / (2.0 * PI * n as f64)
}

/// The roundings a decay is run in: g moved by k ulps changes nothing physical but every
/// rounding from the first step on (as the rest tests of `solver/tests/validation.rs`). The
/// decay of these sub-dp waves depends on the rounding by about ±0.15 in its ratio to the model,
/// so one rounding is not a measurement of the scheme.
const DRAWS: [i64; 5] = tld_solver::scene::ROUNDING_DRAWS;

/// Mode-1 damping from a free decay with screens vs the ζ_eq the mechanical model predicts for the
/// same amplitudes (a consistency check of the mechanical model, docs/model.md): the mean
/// damping ratio `ln(a_0/a_N)/(2πN)` over the decay against the mechanical model's from the same
/// `a_0`, each in five roundings ([`DRAWS`]); the default (not normalised) screen velocity's
/// mean ratio over the roundings within a factor 1.5 and closer to 1 than the Shepard-normalised
/// form's (the reason it is the default). The clean tank (SPH damping without screens) is
/// measured and printed (docs/screens.md). Measured: plain 1.31 (1.25–1.40), Shepard 1.46
/// (1.38–1.56).
#[test]
fn v5_free_decay_damping_matches_zeta_eq() {
    let tank = tank_model(&t3_draft(false));
    let mut clean = t3_draft(false);
    clean.screens.clear();
    let cases = [
        ("plain", t3_draft(false)),
        ("shepard", t3_draft(true)),
        ("no screens", clean),
    ];
    let runs: Vec<(usize, i64)> = (0..cases.len())
        .flat_map(|c| DRAWS.map(|k| (c, k)))
        .collect();
    let out: Vec<(Vec<f64>, f64)> = runs
        .par_iter()
        .map(|&(c, k)| free_decay(&cases[c].1.rounding_draw(k)))
        .collect();
    let t_lin = 2.0 * PI / tank.omega(1);
    let (mut plain, mut means) = (Vec::new(), Vec::new());
    for (c, (name, sc)) in cases.iter().enumerate() {
        let (mut ratios, mut zetas, mut periods) = (Vec::new(), Vec::new(), Vec::new());
        for ((_, k), (a, p)) in runs.iter().zip(&out).filter(|((rc, _), _)| *rc == c) {
            let z = mean_zeta(a);
            let zp = mean_zeta_predicted(&tank, a[0], a.len() - 1, !sc.screens.is_empty());
            println!(
                "decay {name}, g {k:+} ulp: per-cycle amplitude [mm] {:.2?}, mean zeta {z:.4} vs mechanical model {zp:.4} (ratio {:.3})",
                a.iter().map(|v| 1e3 * v).collect::<Vec<_>>(),
                z / zp
            );
            ratios.push(z / zp);
            zetas.push(z);
            periods.push(100.0 * (p / t_lin - 1.0));
        }
        let range = |v: &[f64]| {
            let (lo, hi) = v
                .iter()
                .fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
            (v.iter().sum::<f64>() / v.len() as f64, lo, hi)
        };
        let (r, z, p) = (range(&ratios), range(&zetas), range(&periods));
        println!(
            "decay {name} over {} roundings: ratio mean {:.3} ({:.3}-{:.3}), mean zeta {:.4} ({:.4}-{:.4}), period vs eq. 2.24 {:+.2} % ({:+.2} to {:+.2} %)",
            ratios.len(), r.0, r.1, r.2, z.0, z.1, z.2, p.0, p.1, p.2
        );
        means.push(r.0);
        if *name == "plain" {
            plain = ratios;
        }
    }
    let mean = means[0];
    assert!(
        mean > 1.0 / 1.5 && mean < 1.5,
        "free-decay damping / mechanical model, mean over the roundings = {mean:.3} ({plain:.3?})"
    );
    // the reason for the default: the plain form is the closer to the model
    assert!(
        means[0].ln().abs() < means[1].ln().abs(),
        "plain {:.3} against Shepard {:.3}: the default screen velocity is not the closer",
        means[0],
        means[1]
    );
}

/// V6, larger amplitude (T3, X0/L = 0.016 and 0.031 at β = 1.01, thesis §2.4.2): the run is stable,
/// no particle leaves the tank, and the wave at 0.05 L is a nonlinear standing wave: crests higher
/// than the troughs are deep (eta_max > |eta_min|).
#[test]
fn v6_large_amplitude_nonlinear_and_contained() {
    let scene = t3_draft(false);
    let l = scene.tank.length;
    let res: Vec<PointResult> = [0.016, 0.031]
        .par_iter()
        .map(|x0l| {
            run_point(
                &scene,
                1.01,
                &PointOptions {
                    x0: x0l * l,
                    duration: 20.0,
                    lowpass: Some(5.0),
                    steady: 0.5,
                    ..Default::default()
                },
                None,
            )
            .unwrap()
        })
        .collect();
    for (x0l, r) in [0.016, 0.031].iter().zip(&res) {
        let p = &r.point;
        println!("V6 X0/L = {x0l}: eta/h {:+.4} / {:+.4} (crest/trough {:.2}), Fw {:+.3} / {:+.3}, Fs {:+.3} / {:+.3}, fluid_inside_min {}, wall {:.1} s", p.eta_max / r.depth, p.eta_min / r.depth, p.eta_max / -p.eta_min, p.force_max, p.force_min, p.slosh_max, p.slosh_min, r.fluid_inside_min, r.wall);
        assert_eq!(r.fluid_inside_min, 1.0, "particles escaped at X0/L = {x0l}");
        assert!(p.eta_max.is_finite() && p.force_max.is_finite());
        assert!(
            p.eta_max > 1.1 * -p.eta_min,
            "X0/L = {x0l}: crest {:.4} m not above trough depth {:.4} m",
            p.eta_max,
            -p.eta_min
        );
    }
}
