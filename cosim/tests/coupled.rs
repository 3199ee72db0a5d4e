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
