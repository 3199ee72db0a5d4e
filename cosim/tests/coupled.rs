//! Master + linear mechanical TLD vs the frequency-domain linear models (validates the staggered
//! coupling with a dynamic TLD, the pendulum kinematics and the energy per cycle, eq. 6.31).

use std::f64::consts::PI;
use tld_cosim::excitation::BandLimitedNoise;
use tld_cosim::master::{run, CoSimulation};
use tld_cosim::mech::{MechanicalTld, PendulumTld, RectTank, ScreenDamping, StructureTld};
use tld_cosim::{post, PendulumKind, PendulumTmd, Sdof, SineBase};

#[test]
fn sdof_with_linear_tld_matches_2dof_random_response() {
    let (ms, cs, ks) = (4480.0, 31.0, 55100.0);
    let tank = RectTank::tait_t3();
    let sys = StructureTld {
        ms,
        cs,
        ks,
        tank: tank.clone(),
        n_tanks: 1.0,
    };
    let noise = BandLimitedNoise::new(0.2, 1.2, 165.0, 4096.0, 50.0, 3);
    let s0 = noise.psd_level();
    let it = sys.random_response(s0, 0.2, 1.2);
    let z_tld = it.zeta_tld;
    let lin = sys.random_response_fixed(s0, 0.2, 1.2, z_tld);
    let tld = MechanicalTld::new(
        tank.clone(),
        1,
        ScreenDamping::EquivalentLinear(z_tld - tank.zeta_w(1)),
    );
    let dt = 0.005;
    let skip = 400.0;
    let mut sim =
        CoSimulation::new(Sdof::new(ms, cs, ks).with_force(noise), tld, dt).with_record_every(4);
    sim.run_until(skip + 4096.0, |_| {}).unwrap();
    let h = sim.history();
    let fs = h.fs();
    let rx = post::rms(&h.x(), fs, skip);
    let re = post::rms(&h.eta(2), fs, skip) / (0.95 * PI).cos().abs();
    let (bare, _) = post::sdof_rms_flat(ms, cs, ks, s0, 0.2, 1.2);
    let zs = cs / (2.0 * (ks * ms).sqrt());
    let zeff = post::effective_damping(zs, bare, rx);
    eprintln!(
        "SDOF+TLD: zeta_tld {z_tld:.4}; RMS X sim {rx:.5e} vs 2DOF {:.5e}; eta {re:.4e} vs {:.4e}; zeta_eff {zeff:.4} (lin {:.4})",
        lin.sigma_x,
        lin.sigma_eta,
        post::effective_damping(zs, bare, lin.sigma_x)
    );
    assert!((rx / lin.sigma_x - 1.0).abs() < 0.03);
    assert!((re / lin.sigma_eta - 1.0).abs() < 0.03);
    assert!(
        zeff > 10.0 * zs,
        "the TLD must raise the effective damping well above zeta_s"
    );
}

#[test]
fn pendulum_tmd_with_linear_tld_matches_frequency_domain_and_energy() {
    let tank = RectTank::tait_t3();
    let f1 = tank.omega(1) / (2.0 * PI);
    let (m, zeta) = (1000.0, 0.005);
    let lp = 9.81 / (2.0 * PI * f1).powi(2);
    let x0 = 0.002;
    let beta = 0.93;
    let f = beta * f1;
    let model = PendulumTld {
        m,
        lp,
        zeta,
        tank: tank.clone(),
    };
    let fp = model.response(x0, 2.0 * PI * f);
    let tld = MechanicalTld::new(
        tank.clone(),
        1,
        ScreenDamping::EquivalentLinear(fp.zeta_tld - tank.zeta_w(1)),
    );
    let p = PendulumTmd::new(m, lp, zeta, PendulumKind::SmallAngle)
        .with_base(SineBase::new(x0, f, 3.0));
    let dt = 0.001;
    let h = run(p, tld, dt, 600.0, 1).unwrap();
    let period = 1.0 / f;
    let (xmax, xmin) = post::cycle_peaks(&h.t, &h.x(), period, 20);
    let amp = 0.5 * (xmax - xmin);
    eprintln!(
        "pendulum-TLD: TMD amplitude sim {amp:.5e} vs freq. domain {:.5e}",
        fp.x_tmd.norm()
    );
    assert!((amp / fp.x_tmd.norm() - 1.0).abs() < 0.02);
    // energy dissipated per cycle from the base (eq. 6.31) with F = m a_T - Fx (eq. 6.30)
    let fbase: Vec<f64> = h
        .ax()
        .iter()
        .zip(h.fx())
        .map(|(a, fx)| m * a - fx)
        .collect();
    let e = post::energy_per_cycle(&h.t, &fbase, &h.excitation(), period, 500.0);
    let emean = e.iter().sum::<f64>() / e.len() as f64;
    eprintln!(
        "energy per cycle sim {emean:.5e} vs freq. domain {:.5e} ({} cycles)",
        fp.energy_tmd_tld,
        e.len()
    );
    assert!((emean / fp.energy_tmd_tld - 1.0).abs() < 0.05);
    let full =
        PendulumTmd::new(m, lp, zeta, PendulumKind::Full).with_base(SineBase::new(x0, f, 3.0));
    let tld = MechanicalTld::new(
        tank.clone(),
        1,
        ScreenDamping::EquivalentLinear(fp.zeta_tld - tank.zeta_w(1)),
    );
    let hf = run(full, tld, dt, 600.0, 1).unwrap();
    let (fmax, fmin) = post::cycle_peaks(&hf.t, &hf.x(), period, 20);
    assert!(
        (0.5 * (fmax - fmin) / amp - 1.0).abs() < 0.02,
        "full vs small angle at small amplitude"
    );
}

#[test]
fn decay_damping_recovers_zeta() {
    let (ms, ks) = (100.0f64, 4000.0f64);
    let zeta = 0.02;
    let cs = 2.0 * zeta * (ks * ms).sqrt();
    let h = run(
        Sdof::new(ms, cs, ks).with_state(0.1, 0.0),
        tld_cosim::NoTld,
        1e-3,
        30.0,
        1,
    )
    .unwrap();
    let z = post::decay_damping(&h.x(), 0).unwrap();
    assert!((z / zeta - 1.0).abs() < 0.01, "{z}");
}

#[test]
fn normalised_error_and_interp() {
    let a = [1.0, 2.0, 3.0];
    let b = [1.1, 2.0, 2.7];
    let e = post::normalised_error(&b, &a);
    let exact = ((0.01 + 0.0 + 0.09) / 14.0f64).sqrt();
    assert!((e - exact).abs() < 1e-12);
    assert!((post::interp(&[0.0, 1.0], &[0.0, 2.0], 0.25) - 0.5).abs() < 1e-15);
    assert_eq!(post::normalised_error(&a, &a), 0.0);
}

#[test]
fn splitmix64_reference_value() {
    let mut r = tld_cosim::excitation::SplitMix64(0);
    assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
}

#[test]
fn sine_base_ramp_starts_from_rest_and_derivatives_are_consistent() {
    use tld_cosim::BaseMotion;
    let b = SineBase::new(0.005, 0.55, 2.0);
    assert_eq!((b.disp(0.0), b.vel(0.0), b.acc(0.0)), (0.0, 0.0, 0.0));
    let h = 1e-5;
    for t in [0.3, 1.7, 3.0, 5.0] {
        let vd = (b.disp(t + h) - b.disp(t - h)) / (2.0 * h);
        let ad = (b.vel(t + h) - b.vel(t - h)) / (2.0 * h);
        assert!((vd - b.vel(t)).abs() < 1e-8 && (ad - b.acc(t)).abs() < 1e-6);
    }
    let c = tld_cosim::Chirp {
        x0: 0.01,
        f0: 0.4,
        f1: 0.7,
        duration: 100.0,
    };
    for t in [0.5, 50.0, 120.0] {
        let vd = (c.disp(t + h) - c.disp(t - h)) / (2.0 * h);
        let ad = (c.vel(t + h) - c.vel(t - h)) / (2.0 * h);
        assert!((vd - c.vel(t)).abs() < 1e-7 && (ad - c.acc(t)).abs() < 1e-5);
    }
}

#[test]
fn transient_segment_peak_and_support() {
    use tld_cosim::Signal;
    let src = BandLimitedNoise::new(0.2, 1.2, 1.0, 512.0, 20.0, 5);
    let tr = tld_cosim::TransientSegment::from_signal(&src, 100.0, 35.0, 555.0, 20.0, 10.0);
    let vals: Vec<f64> = (0..2000).map(|i| tr.value(i as f64 * 0.05)).collect();
    let pk = vals.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!((pk - 555.0).abs() < 1e-9);
    assert_eq!(tr.value(9.99), 0.0);
    assert_eq!(tr.value(45.01), 0.0);
}

#[test]
fn config_builds_from_toml_like_json() {
    use tld_cosim::config::*;
    let s: StructureConfig =
        serde_json::from_str(r#"{"kind":"sdof","ms":4480,"cs":31,"ks":55100}"#).unwrap();
    let e: ExcitationConfig =
        serde_json::from_str(r#"{"kind":"noise","sigma":165,"seed":1}"#).unwrap();
    let st = build_structure(&s, &e).unwrap();
    let h = run(st, tld_cosim::NoTld, 0.01, 10.0, 1).unwrap();
    assert!(h.x().iter().any(|v| v.abs() > 0.0));
    let p: StructureConfig =
        serde_json::from_str(r#"{"kind":"pendulum","m":1251,"f_hz":0.55,"zeta":0.003}"#).unwrap();
    let bad: ExcitationConfig = serde_json::from_str(r#"{"kind":"noise","sigma":1}"#).unwrap();
    assert!(build_structure(&p, &bad).is_err());
    let ok: ExcitationConfig =
        serde_json::from_str(r#"{"kind":"sine","x0":0.005,"f_hz":0.55}"#).unwrap();
    assert!(build_structure(&p, &ok).is_ok());
}

#[test]
fn quadratic_screen_tld_matches_statistical_linearisation_under_noise() {
    // Nonlinear (quadratic screen) time-domain TLD on the Table 3.1 structure at sigma_F = 165 N vs
    // the random-linearised 2-DOF model (docs/model.md#linear-equivalent-mechanical-model): effective damping within 5 %.
    let noise = BandLimitedNoise::new(0.2, 1.2, 165.0, 4096.0, 50.0, 3);
    let s0 = noise.psd_level();
    let tank = RectTank::tait_t3();
    let tld = MechanicalTld::new(tank.clone(), 5, ScreenDamping::Quadratic);
    let mut sim =
        CoSimulation::new(Sdof::thesis_random().with_force(noise), tld, 0.005).with_record_every(4);
    sim.run_until(4500.0, |_| {}).unwrap();
    let h = sim.history();
    let rx = post::rms(&h.x(), h.fs(), 400.0);
    let (bare, _) = post::sdof_rms_flat(4480.0, 31.0, 55100.0, s0, 0.2, 1.2);
    let zs = 31.0 / (2.0 * (55100.0f64 * 4480.0).sqrt());
    let sys = StructureTld {
        ms: 4480.0,
        cs: 31.0,
        ks: 55100.0,
        tank,
        n_tanks: 1.0,
    };
    let lin = sys.random_response(s0, 0.2, 1.2);
    let (zq, zl) = (
        post::effective_damping(zs, bare, rx),
        post::effective_damping(zs, bare, lin.sigma_x),
    );
    eprintln!("zeta_eff quadratic {zq:.4} vs linearised {zl:.4}");
    assert!((zq / zl - 1.0).abs() < 0.05);
}
