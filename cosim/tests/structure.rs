//! Structure models, RK–Gill and the staggered master.

use std::f64::consts::PI;
use tld_cosim::excitation::{BandLimitedNoise, Signal};
use tld_cosim::master::{run, CoSimulation};
use tld_cosim::post;
use tld_cosim::rk::rk_gill_step;
use tld_cosim::{NoTld, PendulumKind, PendulumTmd, RigidMassTld, Sdof};

#[test]
fn rk_gill_is_fourth_order() {
    // Damped forced oscillator with a known exact solution: x'' + 2 z w x' + w^2 x = cos(t) ...
    // use y' = -y + sin(t)-type linear system with closed form instead: harmonic oscillator.
    let w = 2.0;
    let exact = |t: f64| [(w * t).cos(), -w * (w * t).sin()];
    let err = |n: usize| {
        let h = 10.0 / n as f64;
        let mut y = [1.0, 0.0];
        for i in 0..n {
            y = rk_gill_step(|_, y: &[f64; 2]| [y[1], -w * w * y[0]], i as f64 * h, &y, h);
        }
        let e = exact(10.0);
        ((y[0] - e[0]).powi(2) + (y[1] - e[1]).powi(2)).sqrt()
    };
    let (e1, e2, e3) = (err(200), err(400), err(800));
    let p1 = (e1 / e2).log2();
    let p2 = (e2 / e3).log2();
    eprintln!("RK-Gill errors {e1:e} {e2:e} {e3:e}, orders {p1:.3} {p2:.3}");
    assert!((p1 - 4.0).abs() < 0.15 && (p2 - 4.0).abs() < 0.15);
    // time-dependent right-hand side: y' = cos(t) y  ->  y = exp(sin t)
    let errt = |n: usize| {
        let h = 5.0 / n as f64;
        let mut y = [1.0];
        for i in 0..n {
            y = rk_gill_step(|t, y: &[f64; 1]| [t.cos() * y[0]], i as f64 * h, &y, h);
        }
        (y[0] - (5.0f64).sin().exp()).abs()
    };
    let p = (errt(100) / errt(200)).log2();
    assert!((p - 4.0).abs() < 0.2, "order {p}");
}

#[test]
fn undamped_pendulum_conserves_energy() {
    let mut p = PendulumTmd::tuned(1251.0, 0.5, 0.0, PendulumKind::Full).with_state(0.3, 0.0);
    let e0 = p.energy();
    let period = 2.0;
    let dt = 1e-3;
    let n = (100.0 * period / dt) as usize;
    let tld = tld_cosim::TldOutput::default();
    let mut worst: f64 = 0.0;
    for i in 0..n {
        tld_cosim::Structure::step(&mut p, i as f64 * dt, dt, &tld);
        worst = worst.max((p.energy() / e0 - 1.0).abs());
    }
    eprintln!("pendulum energy drift over 100 periods: {worst:e}");
    assert!(worst < 1e-6, "{worst}");
}

#[test]
fn full_and_small_angle_agree_at_small_amplitude() {
    let th0 = 0.01;
    let mk = |k| PendulumTmd::tuned(1251.0, 0.5, 0.01, k).with_state(th0, 0.0);
    let hf = run(mk(PendulumKind::Full), NoTld, 1e-3, 40.0, 10).unwrap();
    let hs = run(mk(PendulumKind::SmallAngle), NoTld, 1e-3, 40.0, 10).unwrap();
    let (qf, qs) = (hf.q(), hs.q());
    let amp = qf.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let diff = qf
        .iter()
        .zip(&qs)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    eprintln!("full vs small angle: max |dtheta| {diff:e} of {amp:e}");
    assert!(diff < 2e-3 * amp);
    // and the TLD inputs agree (ax), az is O(theta^2)
    let (af, as_) = (hf.ax(), hs.ax());
    let amax = af.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let ad = af
        .iter()
        .zip(&as_)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(ad < 5e-3 * amax, "{ad} of {amax}");
}

#[test]
fn pendulum_with_rigid_liquid_keeps_frequency_and_adds_mass() {
    // A rigid liquid on a pendulum adds mass m_w to m (its weight via Fz): the frequency stays
    // sqrt(g/Lp) and the base-excited response equals that of a pendulum of mass m + m_w.
    let f = 0.5;
    let dt = 1e-3;
    // same damping coefficient c = 2 zeta omega m (eq. 6.7) in both
    let mk = |m: f64, zeta: f64| {
        PendulumTmd::tuned(m, f, zeta, PendulumKind::Full)
            .with_base(tld_cosim::SineBase::new(0.01, 0.45, 1.0))
    };
    let h1 = run(
        mk(1000.0, 0.02 * 1.251),
        RigidMassTld::new(251.0),
        dt,
        30.0,
        1,
    )
    .unwrap();
    let h2 = run(mk(1251.0, 0.02), NoTld, dt, 30.0, 1).unwrap();
    let (q1, q2) = (h1.q(), h2.q());
    let amp = q2.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let d = q1
        .iter()
        .zip(&q2)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    eprintln!("rigid liquid on pendulum: {d:e} of {amp:e}");
    assert!(d < 5e-3 * amp, "{d} of {amp}");
}

fn zero_crossing_frequency(t: &[f64], x: &[f64]) -> f64 {
    let mut ups = vec![];
    for i in 1..x.len() {
        if x[i - 1] < 0.0 && x[i] >= 0.0 {
            let w = -x[i - 1] / (x[i] - x[i - 1]);
            ups.push(t[i - 1] + w * (t[i] - t[i - 1]));
        }
    }
    (ups.len() - 1) as f64 / (ups[ups.len() - 1] - ups[0])
}

#[test]
fn rigid_mass_tld_shifts_sdof_frequency() {
    let (ms, ks, mw) = (4480.0, 55100.0, 111.0);
    let s = Sdof::new(ms, 0.0, ks).with_state(0.01, 0.0);
    let h = run(s, RigidMassTld::new(mw), 1e-3, 60.0, 1).unwrap();
    let f = zero_crossing_frequency(&h.t, &h.x());
    let f_pred = (ks / (ms + mw)).sqrt() / (2.0 * PI);
    let f_bare = (ks / ms).sqrt() / (2.0 * PI);
    eprintln!("SDOF + rigid liquid: f = {f}, predicted {f_pred}, bare {f_bare}");
    assert!((f / f_pred - 1.0).abs() < 2e-4);
    assert!((f_bare - f_pred) / f_pred > 0.01);
}

#[test]
fn bare_sdof_under_band_limited_noise_matches_analytic_rms() {
    let (ms, cs, ks) = (4480.0, 31.0, 55100.0);
    let sigma_f = 165.0;
    let noise = BandLimitedNoise::new(0.2, 1.2, sigma_f, 4096.0, 50.0, 42);
    let s0 = noise.psd_level();
    let (sx, sa) = post::sdof_rms_flat(ms, cs, ks, s0, 0.2, 1.2);
    let dt = 0.02;
    let skip = 2000.0;
    let sim = CoSimulation::new(Sdof::new(ms, cs, ks).with_force(noise.clone()), NoTld, dt);
    let mut sim = sim;
    sim.run_until(skip + 4096.0, |_| {}).unwrap();
    let h = sim.history();
    let fs = 1.0 / dt;
    let rx = post::rms(&h.x(), fs, skip);
    let ra = post::rms(&h.ax(), fs, skip);
    let rf = post::rms(&h.excitation(), fs, skip);
    eprintln!(
        "bare SDOF: sim RMS X {rx:e} vs analytic {sx:e}; A {ra:e} vs {sa:e}; F {rf} vs {sigma_f}"
    );
    assert!((rf / sigma_f - 1.0).abs() < 0.01);
    assert!((rx / sx - 1.0).abs() < 0.03, "{rx} vs {sx}");
    assert!((ra / sa - 1.0).abs() < 0.03, "{ra} vs {sa}");
    // effective damping of the bare structure is the structural damping (eq. 5.11)
    let zs = cs / (2.0 * (ks * ms).sqrt());
    let zeff = post::effective_damping(zs, sx, rx);
    assert!((zeff / zs - 1.0).abs() < 0.06);
    // squared MAF (eq. 3.17) -> 1 at low frequency, peak ~ 1/(2 zeta)^2 resolved only coarsely;
    // its area gives zeta_eff close to zeta_s
    let x = &h.x()[post::skip_index(fs, skip)..];
    let fr = &h.excitation()[post::skip_index(fs, skip)..];
    let nper = 1 << 16;
    let (f, sxx) = post::welch(x, fs, nper, 0.5);
    let (_, sff) = post::welch(fr, fs, nper, 0.5);
    let maf = post::maf_squared(&sxx, &sff, ks);
    let (fb, mb): (Vec<f64>, Vec<f64>) = f
        .iter()
        .zip(&maf)
        .filter(|(ff, _)| **ff > 0.25 && **ff < 1.15)
        .map(|(a, b)| (*a, *b))
        .unzip();
    let low = post::interp(&fb, &mb, 0.3);
    let r = 0.3 / ((ks / ms).sqrt() / (2.0 * PI));
    assert!(
        (low * (1.0 - r * r).powi(2) - 1.0).abs() < 0.05,
        "MAF at 0.3 Hz {low}"
    );
    let ze = post::effective_damping_from_maf(&fb, &mb, (ks / ms).sqrt() / (2.0 * PI));
    eprintln!("zeta from MAF area {ze:e} vs {zs:e}");
    assert!((ze / zs - 1.0).abs() < 0.25);
}

#[test]
fn noise_is_deterministic_flat_and_band_limited() {
    let a = BandLimitedNoise::new(0.2, 1.2, 100.0, 1024.0, 20.0, 7);
    let b = BandLimitedNoise::new(0.2, 1.2, 100.0, 1024.0, 20.0, 7);
    let c = BandLimitedNoise::new(0.2, 1.2, 100.0, 1024.0, 20.0, 8);
    for t in [0.0, 1.3, 77.7, 2000.0] {
        assert_eq!(a.value(t), b.value(t));
    }
    assert!((a.value(3.3) - c.value(3.3)).abs() > 1e-9);
    let fs = 20.0;
    let x: Vec<f64> = (0..(1024.0 * fs) as usize)
        .map(|i| a.value(i as f64 / fs))
        .collect();
    assert!((post::rms(&x, fs, 0.0) / 100.0 - 1.0).abs() < 1e-6);
    let (f, p) = post::welch(&x, fs, 2048, 0.5);
    let inband: Vec<f64> = f
        .iter()
        .zip(&p)
        .filter(|(ff, _)| **ff > 0.3 && **ff < 1.1)
        .map(|x| *x.1)
        .collect();
    let mean = inband.iter().sum::<f64>() / inband.len() as f64;
    assert!(
        (mean / a.psd_level() - 1.0).abs() < 0.05,
        "{mean} vs {}",
        a.psd_level()
    );
    let out: f64 = f
        .iter()
        .zip(&p)
        .filter(|(ff, _)| **ff > 1.5)
        .map(|x| *x.1)
        .fold(0.0, f64::max);
    assert!(out < 1e-3 * a.psd_level());
}

#[test]
fn csv_has_header_with_units_and_rows() {
    let h = run(
        Sdof::thesis_random().with_state(0.01, 0.0),
        RigidMassTld::new(111.0),
        0.01,
        1.0,
        10,
    )
    .unwrap();
    let mut buf = Vec::new();
    h.write_csv(&mut buf).unwrap();
    let s = String::from_utf8(buf).unwrap();
    let mut lines = s.lines();
    let header = lines.next().unwrap();
    assert!(
        header.starts_with("t [s],") && header.contains("Fx [N]") && header.contains("F_ext [N]")
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 11);
    assert_eq!(rows[0].split(',').count(), header.split(',').count());
}
