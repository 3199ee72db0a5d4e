//! Structure–TLD co-simulation through the packaged FMU (docs/validation.md V7, V8), driven by the
//! library's FMI importer (`tld::fmu_host`) and the staggered master of tld-cosim.
//!
//! Physics accuracy is not the point here (coarse particles keep each test well under a minute):
//! the tests show the coupling works through the real `.fmu` — the TLD damps the SDOF, and the
//! pendulum TMD–TLD with vertical input stays stable — and print the measured numbers.

mod fmu_support;

use std::time::Instant;
use tld::fmu_host::{FmuTld, Param};
use tld_cosim::mech::{MechanicalTld, RectTank, ScreenDamping, StructureTld};
use tld_cosim::{
    post, BandLimitedNoise, CoSimulation, PendulumKind, PendulumTmd, Sdof, SineBase, TldModel,
};

/// Coarse FMU parameters: draft preset overridden by dp = 14 mm (docs/accuracy-cost.md).
fn coarse() -> Vec<(&'static str, Param)> {
    vec![("dp", Param::Real(0.014)), ("dt", Param::Real(1e-3))]
}

#[test]
fn fmu_importer_reports_errors_with_the_fmu_log() {
    let fmu = fmu_support::fmu();
    let e = FmuTld::load(&fmu, "bad", &[("h", Param::Real(-1.0))], false)
        .err()
        .expect("negative depth must fail");
    assert!(e.contains("fmi2Error") || e.contains("h"), "{e}");
    println!("error for h = -1:\n{e}");
    let e = FmuTld::load(&fmu, "bad", &[("nonsense", Param::Real(1.0))], false)
        .err()
        .expect("unknown variable");
    assert!(e.contains("nonsense"), "{e}");
    let mut t = FmuTld::load(&fmu, "ok", &coarse(), false).expect("load");
    let o = t.initial_output().unwrap();
    // Liquid at rest: Fx = 0, Fz = -rho g h L b (T3 defaults), within the SPH discretisation.
    let mw = RectTank::tait_t3().water_mass();
    assert!(o.fx.abs() < 1e-6 * mw * 9.81, "{o:?}");
    assert!((o.fz + mw * 9.81).abs() < 0.1 * mw * 9.81, "{o:?}");
    let e = t.step(1e-3, f64::NAN, 0.0).expect_err("NaN input");
    println!("error for ax = NaN:\n{e}");
    assert!(e.contains("ax"), "{e}");
}

/// Violent shaking at a coarse step (dt = 1.8 ms at dp = 14 mm, square wave ±4 m/s²) breaks the
/// time-step limit of the full step; the FMU's doStep halves its internal step itself
/// (`Solver::advance`), so every communication step succeeds, and two instances fed the same
/// inputs give the same outputs.
#[test]
fn violent_steps_are_absorbed_by_the_fmu() {
    let fmu = fmu_support::fmu();
    let (h, n) = (1.8e-3, 1500);
    let p = [("dp", Param::Real(0.014)), ("dt", Param::Real(h))];
    let mut first = FmuTld::load(&fmu, "first", &p, false).unwrap();
    let mut second = FmuTld::load(&fmu, "second", &p, false).unwrap();
    let ax = |k: usize| {
        if (((k as f64 * h) / 0.8) as usize).is_multiple_of(2) {
            4.0
        } else {
            -4.0
        }
    };
    for k in 0..n {
        let a = first
            .step(h, ax(k), 0.0)
            .unwrap_or_else(|e| panic!("step {k}: {e}"));
        let b = second
            .step(h, ax(k), 0.0)
            .unwrap_or_else(|e| panic!("second instance, step {k}: {e}"));
        assert!(a.fx.is_finite());
        assert_eq!(a, b, "step {k}: the same inputs must give the same outputs");
    }
}

/// V7 through the FMU: the T3 TLD on the 'Random' structure (Table 3.1, ζ_s = 0.099 %) under
/// σ_F = 165 N band-limited white noise. Record: 40 s simulated at a 1 ms communication step,
/// statistics over 10–40 s (the TLD-equipped system decays in ~1/(ζ ω) ≈ 6 s at ζ ≈ 5 %).
#[test]
fn sdof_tld_through_fmu_raises_effective_damping() {
    let fmu = fmu_support::fmu();
    let Sdof { ms, cs, ks, .. } = Sdof::thesis_random();
    let noise = BandLimitedNoise::thesis(165.0, 1);
    let (duration, dt, skip) = (40.0, 1e-3, 10.0);
    let tld = FmuTld::load(&fmu, "sdof", &coarse(), false).expect("load FMU");
    let mut sim = CoSimulation::new(Sdof::new(ms, cs, ks).with_force(noise.clone()), tld, dt)
        .with_record_every(10);
    let t0 = Instant::now();
    sim.run_until(duration, |_| {}).expect("co-simulation");
    let wall = t0.elapsed().as_secs_f64();
    let fluid = sim.tld.fluid_inside().unwrap();
    let h = sim.history();
    let fs = h.fs();
    let sx = post::rms(&h.x(), fs, skip);
    let sa = post::rms(&h.ax(), fs, skip);
    let (bx, ba) = post::sdof_rms_flat(ms, cs, ks, noise.psd_level(), 0.2, 1.2);
    let zeta_s = cs / (2.0 * (ks * ms).sqrt());
    let zeta_eff = post::effective_damping(zeta_s, bx, sx);
    println!(
        "SDOF-TLD through the FMU (dp 14 mm, dt 1 ms, {duration} s, stats after {skip} s): wall {wall:.1} s ({:.2} wall-s/s); \
         RMS X {sx:.4e} m (bare analytic {bx:.4e}), RMS a {sa:.4e} m/s2 (bare {ba:.4e}); zeta_eff = {:.2} % (zeta_s = {:.3} %); fluid_inside {fluid:.4}",
        wall / duration,
        100.0 * zeta_eff,
        100.0 * zeta_s
    );
    assert!(sx.is_finite() && sx > 0.0);
    assert!(zeta_eff > 0.01, "zeta_eff = {zeta_eff}");
    assert!(sx < 0.5 * bx);
    assert!(fluid > 0.99, "fluid_inside = {fluid}");
}

/// Squared MAF (H1 estimate) of the 'Random' SDOF + T3 TLD through the FMU at the `draft` preset
/// under σ_F white noise (seed 1): `duration` s at a 1 ms communication step, the first `skip` s
/// dropped, 82 s Hann segments; returns the peaks around f_s and the wall time.
/// What [`sdof_tld_maf`] measured on one record.
struct MafRecord {
    /// Peaks of the squared MAF (H1) around f_s.
    peaks: post::SplitPeaks,
    /// RMS structure displacement after the skipped start, m.
    rms_x: f64,
    /// The same with the linear equivalent mechanical TLD (quadratic screens) on the same record, m.
    rms_x_mech: f64,
    /// Wall time of the SPH run, s.
    wall: f64,
}

fn sdof_tld_maf(name: &str, sigma: f64, duration: f64, skip: f64) -> MafRecord {
    let fmu = fmu_support::fmu();
    let Sdof { ms, cs, ks, .. } = Sdof::thesis_random();
    let params = [("preset", Param::Str("draft".into()))];
    let tld = FmuTld::load(&fmu, name, &params, false).expect("load FMU");
    let noise = BandLimitedNoise::thesis(sigma, 1);
    let mut sim =
        CoSimulation::new(Sdof::new(ms, cs, ks).with_force(noise), tld, 1e-3).with_record_every(10);
    let t0 = Instant::now();
    sim.run_until(duration, |_| {}).expect("co-simulation");
    let wall = t0.elapsed().as_secs_f64();
    assert!(sim.tld.fluid_inside().unwrap() > 0.999);
    let h = sim.history();
    let fs = h.fs();
    let i0 = post::skip_index(fs, skip);
    let m = post::maf_estimate(&h.x()[i0..], &h.excitation()[i0..], fs, ks, 8192);
    let f_s = (ks / ms).sqrt() / (2.0 * std::f64::consts::PI);
    let peaks = post::split_peaks(&m.f, &m.h1, f_s, 0.45, 0.70).expect("MAF around f_s");
    let rms_x = post::rms(&h.x(), fs, skip);
    let mech = MechanicalTld::new(RectTank::tait_t3(), 1, ScreenDamping::Quadratic);
    let noise = BandLimitedNoise::thesis(sigma, 1);
    let hm = tld_cosim::master::run(
        Sdof::new(ms, cs, ks).with_force(noise),
        mech,
        1e-3,
        duration,
        10,
    )
    .expect("mechanical model");
    MafRecord {
        peaks,
        rms_x,
        rms_x_mech: post::rms(&hm.x(), hm.fs(), skip),
        wall,
    }
}

/// V7 through the FMU: the squared MAF of the SDOF–TLD splits into two peaks around f_s at a low
/// force level and is one peak at σ_F = 165 N — what the linear mechanical model predicts for
/// this tank (`structure_tld_maf_splits_at_low_force_and_merges_at_high_force`: at 165 N the
/// screens' amplitude-dependent damping, ζ_TLD ≈ 14 %, is far above optimal; the thesis, §3.4.1:
/// "as the excitation force is increased … the MAF returns to a single peaked curve"). The peak
/// frequencies of the split MAF agree with the linear model's under the same force spectrum
/// within 1.5 frequency bins (bin 0.0122 Hz). On the same force records the RMS structure
/// displacement is within 15 % of the linear equivalent mechanical TLD's (quadratic screens;
/// measured here 1.00 at 30 N and 1.09 at 165 N; on 400 s records 1.03 at 26 N to 1.10 at 165 N,
/// docs/cosim.md), and the effective
/// damping falls from 30 N to 165 N (past the thesis's optimal force level, 52.4 N).
/// Both records: 300 s at `draft`, statistics after 30 s, run concurrently.
#[test]
fn sdof_tld_maf_splits_at_low_force_and_is_single_at_165_n() {
    let (low, high) = std::thread::scope(|sc| {
        let low = sc.spawn(|| sdof_tld_maf("maf30", 30.0, 300.0, 30.0));
        let high = sc.spawn(|| sdof_tld_maf("maf165", 165.0, 300.0, 30.0));
        (low.join().unwrap(), high.join().unwrap())
    });
    let (w1, w2) = (low.wall, high.wall);
    // the same force record (seed 1, scaled) with the TLD's linear equivalent mechanical model
    let (r_low, r_high) = (low.rms_x / low.rms_x_mech, high.rms_x / high.rms_x_mech);
    // eq. 5.11 with the analytic bare RMS, which scales with sigma_F: the ratio of the two levels
    let damping_ratio = (high.rms_x / 165.0).powi(2) / (low.rms_x / 30.0).powi(2);
    println!(
        "RMS X through the FMU / mechanical model on the same record: 30 N {:.3e} / {:.3e} m ({r_low:.3}), \
         165 N {:.3e} / {:.3e} m ({r_high:.3}); zeta_eff(30 N) / zeta_eff(165 N) = {damping_ratio:.3}",
        low.rms_x, low.rms_x_mech, high.rms_x, high.rms_x_mech
    );
    let (low, high) = (low.peaks, high.peaks);
    // the linear model's peaks at 30 N on a fine grid (about 0.513 and 0.586 Hz)
    let model = StructureTld::thesis_random_t3();
    let zeta = model.random_response(30.0 * 30.0, 0.2, 1.2).zeta_tld;
    let f: Vec<f64> = (0..=250).map(|i| 0.45 + 0.001 * i as f64).collect();
    let y: Vec<f64> = f.iter().map(|&fq| model.maf_squared(fq, zeta)).collect();
    let f_s = (model.ks / model.ms).sqrt() / (2.0 * std::f64::consts::PI);
    let linear = post::split_peaks(&f, &y, f_s, 0.45, 0.70).unwrap();
    println!(
        "squared MAF (H1) through the FMU, draft, 270 s analysed: sigma_F = 30 N: {low:?}, dip/peak {:.2}; \
         linear model: {linear:?}; 165 N: {high:?}, dip/peak {:.2}; wall {w1:.0} s and {w2:.0} s (concurrent)",
        low.dip_ratio(),
        high.dip_ratio()
    );
    assert!(low.dip_ratio() < 0.6, "30 N: no double peak: {low:?}");
    let bin = 100.0 / 8192.0;
    assert!(
        (low.lower.0 - linear.lower.0).abs() <= 1.5 * bin,
        "{low:?} vs {linear:?}"
    );
    assert!(
        (low.upper.0 - linear.upper.0).abs() <= 1.5 * bin,
        "{low:?} vs {linear:?}"
    );
    assert!(
        high.dip_ratio() > 0.85,
        "165 N: not a single peak: {high:?}"
    );
    // Tait's equivalent mechanical model is the thesis's engineering reference for this tank
    // (chapter 5); the SPH TLD's structure response stays within 15 % of it on the same record
    for (sigma, r) in [(30.0, r_low), (165.0, r_high)] {
        assert!(
            (r - 1.0).abs() < 0.15,
            "{sigma} N: RMS X SPH / mechanical = {r}"
        );
    }
    // past the optimal force level (thesis §5.3: 52.4 N) the screens over-damp the TLD: the
    // effective damping falls (linear model 3.30 % at 30 N, 2.90 % at 165 N: ratio 1.14)
    assert!(
        damping_ratio > 1.05,
        "zeta_eff(30 N) / zeta_eff(165 N) = {damping_ratio}"
    );
}

/// Table 6.1 System 2 (f_TMD = 0.60 Hz, ζ_TMD = 0.43 %, h = 113 mm, tank 0.889 m × 0.785 m, total
/// mass 1251 kg) with damping elements at 25/50/75 % (loss coefficient: see examples/pendulum_tmd.rs).
/// dp = 14 mm; dt = 0.5 ms (1 ms violates the D-step limit 0.1 h / u_max near resonance: splashes
/// reach ~2 m/s at the walls).
fn table61_params(cl: f64) -> Vec<(&'static str, Param)> {
    let mut p = vec![("dp", Param::Real(0.014)), ("dt", Param::Real(5e-4))];
    p.extend([
        ("L", Param::Real(0.889)),
        ("b", Param::Real(0.785)),
        ("h", Param::Real(0.113)),
        ("screens", Param::Str("0.25,0.5,0.75".into())),
        ("Cl", Param::Real(cl)),
    ]);
    p
}

fn pendulum_point(kind: PendulumKind, beta: f64, duration: f64) -> (f64, f64, f64, f64, f64) {
    let fmu = fmu_support::fmu();
    let (f_tmd, zeta, x0, cl) = (0.60, 0.0043, 0.005, 0.166);
    let m_w = RectTank::clean(0.889, 0.785, 0.113).water_mass();
    let pend = PendulumTmd::tuned(1251.0 - m_w, f_tmd, zeta, kind).with_base(SineBase::new(
        x0,
        beta * f_tmd,
        2.0,
    ));
    let tld = FmuTld::load(&fmu, "pendulum", &table61_params(cl), false).expect("load FMU");
    let mut sim = CoSimulation::new(pend, tld, 5e-4).with_record_every(20);
    let t0 = Instant::now();
    sim.run_until(duration, |_| {})
        .expect("pendulum co-simulation stays stable");
    let wall = t0.elapsed().as_secs_f64();
    let fluid = sim.tld.fluid_inside().unwrap();
    let h = sim.history();
    let fs = h.fs();
    let skip = duration / 2.0;
    let eta = (0..3)
        .map(|i| post::peak(&h.eta(i), fs, skip))
        .fold(0.0, f64::max);
    let x = post::peak(&h.x(), fs, skip);
    let az = post::peak(&h.az(), fs, 0.0);
    assert!(h.x().iter().all(|v| v.is_finite()) && x < 0.5, "X peak {x}");
    assert!(fluid > 0.98, "fluid_inside {fluid}");
    // Per-cycle wave amplitude at the left probe over the last 3 full cycles (less splash-sensitive
    // than the peak).
    let (emax, emin) = post::cycle_peaks(&h.t, &h.eta(0), 1.0 / (beta * 0.60), 3);
    println!(
        "  {kind:?} beta {beta:.2}: eta_left per-cycle amplitude over the last 3 cycles {:.4e} m",
        0.5 * (emax - emin)
    );
    (x, eta, az, fluid, wall)
}

/// V8 through the FMU: a short sweep 0.8–1.2 f_TMD at X0 = 5 mm with the full pendulum (vertical
/// input `az` active) runs stable (6 s per point after a 2-cycle ramp).
#[test]
fn pendulum_tmd_tld_sweep_through_fmu_is_stable() {
    let dur = 6.0;
    for beta in [0.8, 1.0, 1.2] {
        let (x, eta, az, fluid, wall) = pendulum_point(PendulumKind::Full, beta, dur);
        println!("beta {beta:.2} full: peak X {x:.4e} m, peak eta {eta:.4e} m, peak az {az:.3e} m/s2, fluid_inside {fluid:.4}, wall {wall:.1} s for {dur} s");
        assert!(az > 0.0, "vertical input must be active");
    }
}

/// Thesis §6.5: full (eq. 6.6) vs small-angle (eq. 6.33) pendulum at beta = 1 over a short record
/// (10 s; peaks over the last 5 s — a transient, not the thesis's steady state): measured and printed.
#[test]
fn pendulum_full_vs_small_angle_wave_heights() {
    let dur = 10.0;
    let (xf, ef, azf, _, wf) = pendulum_point(PendulumKind::Full, 1.0, dur);
    let (xs, es, azs, _, ws) = pendulum_point(PendulumKind::SmallAngle, 1.0, dur);
    println!(
        "beta 1.00 over {dur} s (peaks over the last {:.0} s): full peak X {xf:.4e} m, eta {ef:.4e} m, az {azf:.3e} m/s2 (wall {wf:.1} s); \
         small-angle peak X {xs:.4e} m, eta {es:.4e} m, az {azs:.1e} (wall {ws:.1} s); small-angle / full wave height = {:.3} (thesis: ~0.75 at steady state)",
        dur / 2.0,
        es / ef
    );
    assert!(azf > 0.0 && azs == 0.0);
    assert!(ef > 0.0 && es > 0.0);
}
