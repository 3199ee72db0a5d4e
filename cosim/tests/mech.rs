//! Linear mechanical model vs the computed reference tables in tests/data (linear potential-flow
//! modal solution of the Tait tank with equivalent screen damping; each file's header states how
//! it was computed; equations in docs/model.md#linear-equivalent-mechanical-model).

use tld_cosim::excitation::SineBase;
use tld_cosim::mech::{FreqPoint, MechanicalTld, RectTank, ScreenDamping, StructureTld};
use tld_cosim::post;

fn read_csv(name: &str) -> Vec<Vec<f64>> {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with(|c: char| c.is_alphabetic()))
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

#[test]
fn tait_tank_constants() {
    let t = RectTank::tait_t3();
    let f1 = t.omega(1) / (2.0 * std::f64::consts::PI);
    assert!((f1 - 0.54591).abs() < 5e-5, "f1 = {f1}");
    assert!((t.m_eq() / t.water_mass() - 0.7724).abs() < 5e-4);
    assert!(
        (t.zeta_w(1) - 0.0015).abs() < 5e-5,
        "zeta_w = {}",
        t.zeta_w(1)
    );
    // zeta_eq = 3.889 a/L with a = Gamma_1 X (docs/model.md#linear-equivalent-mechanical-model)
    let x = 0.01;
    let a = t.participation(1) * x;
    assert!((t.zeta_eq_sin(x) - 3.889 * a / t.l).abs() < 1e-3 * t.zeta_eq_sin(x));
    // random form factor 1.880
    assert!((t.zeta_eq_random(x) / t.zeta_eq_sin(x) - 1.880).abs() < 1e-3);
}

fn check(p: &FreqPoint, row: &[f64], tol: f64) -> f64 {
    let e = (p.eta_over_a() / row[0] - 1.0)
        .abs()
        .max((p.force_norm() / row[2] - 1.0).abs());
    let de = (FreqPoint::lag_deg(p.eta_wall) - row[1])
        .abs()
        .min(360.0 - (FreqPoint::lag_deg(p.eta_wall) - row[1]).abs());
    let df = (FreqPoint::lag_deg(p.force) - row[3])
        .abs()
        .min(360.0 - (FreqPoint::lag_deg(p.force) - row[3]).abs());
    assert!(
        e < tol,
        "magnitude rel err {e} at {row:?}: eta {} F {}",
        p.eta_over_a(),
        p.force_norm()
    );
    assert!(
        de < 0.05 && df < 0.05,
        "phase err {de} {df} at {row:?}: {} {}",
        FreqPoint::lag_deg(p.eta_wall),
        FreqPoint::lag_deg(p.force)
    );
    e
}

#[test]
fn clean_tank_frequency_response_matches_reference() {
    let t = RectTank::clean(0.966, 0.966, 0.119);
    let w1 = t.omega(1);
    let mut worst: f64 = 0.0;
    for row in read_csv("linear_clean_tank_tait_L0.966_h0.119.csv") {
        let a = 0.001;
        let p = t.frequency_response(a, row[0] * w1, 25, false);
        worst = worst.max(check(&p, &row[1..], 2e-3));
    }
    eprintln!("clean tank worst rel err {worst:e}");
}

#[test]
fn equivalent_model_frequency_response_matches_reference() {
    let t = RectTank::tait_t3();
    let w1 = t.omega(1);
    let mut worst: f64 = 0.0;
    for row in read_csv("linear_equivalent_model_tait_tank.csv") {
        let a = row[0] * t.l;
        let p = t.frequency_response(a, row[1] * w1, 25, true);
        worst = worst.max(check(&p, &row[2..6], 2e-3));
        assert!(
            (p.zeta1 / row[6] - 1.0).abs() < 2e-3,
            "zeta {} vs {}",
            p.zeta1,
            row[6]
        );
    }
    eprintln!("equivalent model worst rel err {worst:e}");
}

#[test]
fn time_domain_linear_model_matches_frequency_domain() {
    // Equivalent-linear screen damping fixed at the frequency-domain value: the steady-state time
    // response of the single-mode model must reproduce the mode-1 frequency response.
    let t = RectTank::tait_t3();
    let a = 0.0025 * t.l;
    let beta = 0.95;
    let fp = t.frequency_response(a, beta * t.omega(1), 1, true);
    let mut tld = MechanicalTld::new(
        t.clone(),
        1,
        ScreenDamping::EquivalentLinear(fp.zeta1 - t.zeta_w(1)),
    );
    let f = beta * t.omega(1) / (2.0 * std::f64::consts::PI);
    let base = SineBase::new(a, f, 0.0);
    let dt = 0.002;
    let rec = tld_cosim::mech::shake_table(&mut tld, &base, dt, 400.0).unwrap();
    let (tt, out) = (rec.t, rec.out);
    let period = 1.0 / f;
    let eta_r: Vec<f64> = out.iter().map(|o| o.eta[2]).collect();
    let fx: Vec<f64> = out.iter().map(|o| o.fx).collect();
    let (emax, emin) = post::cycle_peaks(&tt, &eta_r, period, 10);
    let (fmax, fmin) = post::cycle_peaks(&tt, &fx, period, 10);
    // eta at 0.95 L for mode 1 = Gamma_1 X_1 cos(0.95 pi) magnitude
    let eta_ref = fp.x1.norm() * t.participation(1) * (0.95 * std::f64::consts::PI).cos().abs();
    assert!(
        (0.5 * (emax - emin) / eta_ref - 1.0).abs() < 0.01,
        "{emax} {emin} {eta_ref}"
    );
    assert!(
        (0.5 * (fmax - fmin) / fp.force.norm() - 1.0).abs() < 0.01,
        "{fmax} {fmin} {}",
        fp.force.norm()
    );
}

#[test]
fn quadratic_screen_close_to_equivalent_linear_at_resonance() {
    // Energy equivalence: the quadratic screen model's steady amplitude is close to the amplitude
    // iteration's (exact for a sinusoidal response of the velocity).
    let t = RectTank::tait_t3();
    let a = 0.005 * t.l;
    let fp = t.frequency_response(a, t.omega(1), 1, true);
    let mut tld = MechanicalTld::new(t.clone(), 1, ScreenDamping::Quadratic);
    let f = t.omega(1) / (2.0 * std::f64::consts::PI);
    let rec =
        tld_cosim::mech::shake_table(&mut tld, &SineBase::new(a, f, 0.0), 0.002, 300.0).unwrap();
    let (tt, out) = (rec.t, rec.out);
    let eta_r: Vec<f64> = out.iter().map(|o| o.eta[2]).collect();
    let (emax, emin) = post::cycle_peaks(&tt, &eta_r, 1.0 / f, 10);
    let eta_ref = fp.x1.norm() * t.participation(1) * (0.95 * std::f64::consts::PI).cos().abs();
    let r = 0.5 * (emax - emin) / eta_ref;
    assert!((r - 1.0).abs() < 0.03, "ratio {r}");
}

#[test]
fn sign_convention_held_acceleration() {
    use tld_cosim::TldModel;
    // Quasi-static ramp of a held ax > 0: eta_left > 0 > eta_right, Fx -> -m_w ax, static tilt.
    let t = RectTank::tait_t3();
    let mut tld = MechanicalTld::new(t.clone(), 25, ScreenDamping::EquivalentLinear(0.5));
    let mut o = tld_cosim::tld::TldOutput::default();
    let dt = 0.005;
    for i in 0..40000 {
        let ti = i as f64 * dt;
        let ax = 0.1 * 0.5 * (1.0 - (std::f64::consts::PI * (ti / 150.0).min(1.0)).cos());
        o = tld.step(dt, ax, 0.0).unwrap();
    }
    assert!(o.eta[0] > 0.0 && o.eta[2] < 0.0, "{:?}", o.eta);
    assert!(
        (o.fx / (-t.water_mass() * 0.1) - 1.0).abs() < 2e-3,
        "{}",
        o.fx
    );
    // linear tilt of the surface: eta(0.05 L) = (0.5 - 0.05) L ax / g (quasi-static check of §8.2)
    let tilt = 0.45 * t.l * 0.1 / t.g;
    assert!(
        (o.eta[0] / tilt - 1.0).abs() < 0.02,
        "{} vs {}",
        o.eta[0],
        tilt
    );
    assert!(o.eta[1].abs() < 1e-6 * tilt.abs() + 1e-9);
}

#[test]
fn structure_tld_2dof_reduces_response() {
    let s = StructureTld::thesis_random_t3();
    let s0 = 165.0f64.powi(2) / 1.0;
    let r = s.random_response(s0, 0.2, 1.2);
    let (bare, _) = post::sdof_rms_flat(4480.0, 31.0, 55100.0, s0, 0.2, 1.2);
    let zeta_s = 31.0 / (2.0 * (55100.0f64 * 4480.0).sqrt());
    let zeff = post::effective_damping(zeta_s, bare, r.sigma_x);
    eprintln!(
        "2DOF: sigma_x {} bare {} zeta_tld {} zeta_eff {}",
        r.sigma_x, bare, r.zeta_tld, zeff
    );
    assert!(zeff > 5.0 * zeta_s);
    assert!(r.zeta_tld > t_zw());
}

fn t_zw() -> f64 {
    RectTank::tait_t3().zeta_w(1)
}

/// The linear structure–TLD model under the thesis's band-limited force (Table 3.1 structure, T3
/// with its screens, ζ_TLD iterated on the random amplitude): below its optimal damping (σ_F = 30 N,
/// ζ_TLD ≈ 4.5 %; the optimum is at σ_F ≈ 58 N, next test) the squared MAF splits into two peaks around f_s; at σ_F = 165 N the screens'
/// amplitude-dependent damping (ζ_TLD ≈ 14 %) is far above optimal and the MAF is one peak near
/// f_s (thesis §3.4.1: the MAF returns to a single peak as the excitation grows).
#[test]
fn structure_tld_maf_splits_at_low_force_and_merges_at_high_force() {
    let s = StructureTld::thesis_random_t3();
    let fs = (55100.0f64 / 4480.0).sqrt() / (2.0 * std::f64::consts::PI);
    let f: Vec<f64> = (0..=250).map(|i| 0.45 + 0.001 * i as f64).collect();
    let peaks = |sigma: f64| {
        let z = s.random_response(sigma * sigma, 0.2, 1.2).zeta_tld;
        let y: Vec<f64> = f.iter().map(|&fq| s.maf_squared(fq, z)).collect();
        (z, post::split_peaks(&f, &y, fs, 0.45, 0.70).unwrap())
    };
    let (z_low, low) = peaks(30.0);
    let (z_high, high) = peaks(165.0);
    eprintln!("sigma_F 30 N: zeta_TLD {z_low:.4} {low:?}; 165 N: zeta_TLD {z_high:.4} {high:?}");
    assert!(low.dip_ratio() < 0.3, "{low:?}");
    assert!(low.lower.0 < 0.53 && low.upper.0 > 0.57, "{low:?}");
    assert!(high.dip_ratio() > 0.95, "{high:?}");
    assert!(z_high > 2.0 * z_low);
}

/// The RMS force at which the amplitude-dependent screen damping is optimal: thesis §5.3 gives
/// σ_F = 52.4 N for this structure–TLD system (Table 3.1 'Random' structure, T3 with Cl = 2.16 at
/// 0.4 L / 0.6 L, mass ratio 1.9 %, tuning 98 %). In the linear model (ζ_TLD iterated on the
/// random amplitude) the effective damping (eq. 5.11, bare σ_X analytic from the same flat
/// spectrum) peaks at σ_F ≈ 58 N with ζ_TLD ≈ 6.9 % — Warburton's optimum for a random force on
/// the structure, sqrt(μ (1 + 3μ/4) / (4 (1 + μ)(1 + μ/2))) = 6.8 % at μ = 1.9 %. The
/// optimum is flat (ζ_eff within 1.5 % over 45–70 N), so 15 % is the tolerance; the thesis's
/// 165 N case (Λ = σ_F / 52.4 N = 3.15) is over-damped by a factor of two.
#[test]
fn optimal_force_level_matches_the_thesis() {
    let s = StructureTld::thesis_random_t3();
    let zs = s.cs / (2.0 * (s.ks * s.ms).sqrt());
    let zeta_eff = |sigma: f64| {
        let s0 = sigma * sigma; // flat one-sided PSD over the 1 Hz band
        let r = s.random_response(s0, 0.2, 1.2);
        let (bare, _) = post::sdof_rms_flat(s.ms, s.cs, s.ks, s0, 0.2, 1.2);
        (post::effective_damping(zs, bare, r.sigma_x), r.zeta_tld)
    };
    let (sigma_opt, (ze_opt, zt_opt)) = (0..=160)
        .map(|i| 20.0 + 0.5 * i as f64)
        .map(|sg| (sg, zeta_eff(sg)))
        .fold(
            (0.0, (0.0, 0.0)),
            |b, c| if c.1 .0 > b.1 .0 { c } else { b },
        );
    let mu = s.tank.m_eq() / s.ms;
    let warburton = (mu * (1.0 + 0.75 * mu) / (4.0 * (1.0 + mu) * (1.0 + 0.5 * mu))).sqrt();
    let (ze_165, zt_165) = zeta_eff(165.0);
    eprintln!(
        "optimum sigma_F {sigma_opt} N: zeta_eff {ze_opt:.4}, zeta_TLD {zt_opt:.4} (Warburton {warburton:.4}, mu {mu:.4}); 165 N: zeta_eff {ze_165:.4}, zeta_TLD {zt_165:.4}"
    );
    assert!(
        (sigma_opt - 52.4f64).abs() < 0.15 * 52.4,
        "optimal sigma_F {sigma_opt} N vs the thesis's 52.4 N"
    );
    assert!(
        (zt_opt - warburton).abs() < 0.1 * warburton,
        "{zt_opt} vs {warburton}"
    );
    assert!(zt_165 > 1.8 * zt_opt && ze_165 < 0.85 * ze_opt);
}
