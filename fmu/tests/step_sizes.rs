//! How the host cuts time must not change the liquid (docs/fmu.md, "Communication step size"):
//! steps shorter than dt, non-multiples of dt and irregular sequences of steps advance the same
//! SPH as regular steps; outputs are those of the last completed internal step (no direct
//! feedthrough from ax, az); a state saved inside a pending internal step replays bit for bit.
//! Driven through `Component` (the safe Rust side of the FMI calls), the draft preset.

use std::f64::consts::PI;
use TunedLiquidDamper::shell::scalar::TypedVr;
use TunedLiquidDamper::testing::initialised_component;
use TunedLiquidDamper::vars::{
    AX, AZ, DP, DT, ETA_CENTER, ETA_LEFT, ETA_RIGHT, FX, FZ, PRESET, SCENE,
};
use TunedLiquidDamper::Component as Instance;

/// A draft-preset T3 instance (dp = 10 mm, dt = 1 ms), initialised at t = 0.
fn draft() -> Instance {
    initialised_component("steps", &[], &[(PRESET, "draft")])
}

/// Fx, Fz, eta_left, eta_center, eta_right.
fn outputs(i: &mut Instance) -> [f64; 5] {
    let vrs = [FX, FZ, ETA_LEFT, ETA_CENTER, ETA_RIGHT].map(|v| v.vr());
    let mut out = [0.0; 5];
    i.get_real(&vrs, &mut out).unwrap();
    out
}

/// Liquid weight rho g h L b of the T3 tank (N): Fz at rest is minus this.
fn weight() -> f64 {
    1000.0 * 9.81 * 0.119 * 0.966 * 0.966
}

/// First sloshing frequency of the T3 tank (Hz): (1/2 pi) sqrt(pi g / L tanh(pi h / L)).
fn f1() -> f64 {
    let (l, h, g) = (0.966, 0.119, 9.81);
    (PI * g / l * (PI * h / l).tanh()).sqrt() / (2.0 * PI)
}

/// Resonant excitation: 0.5 m/s2 at f1.
fn ax(t: f64) -> f64 {
    0.5 * (2.0 * PI * f1() * t).sin()
}

/// Seeded splitmix64 in [0, 1).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Irregular communication steps covering [0, stop]: log-uniform between 1e-9 s and 23 ms,
/// the last one clipped at the stop time.
fn irregular_steps(stop: f64, seed: u64) -> Vec<f64> {
    let mut rng = Rng(seed);
    let (lo, hi) = (1e-9f64.ln(), 0.023f64.ln());
    let (mut t, mut steps) = (0.0, Vec::new());
    while t < stop {
        let h = (lo + (hi - lo) * rng.next()).exp().min(stop - t);
        steps.push(h);
        t += h;
    }
    steps
}

/// Run `steps` from t = 0 with ax held at its value at each communication point; the outputs
/// (t, Fx, Fz, eta x3) after every step.
fn run(i: &mut Instance, steps: &[f64]) -> Vec<(f64, [f64; 5])> {
    let mut t = 0.0;
    let mut rec = Vec::with_capacity(steps.len());
    for &h in steps {
        i.set_real(&[AX.vr()], &[ax(t)]).unwrap();
        i.do_step(t, h)
            .unwrap_or_else(|e| panic!("doStep at t = {t} s by {h} s: {e}"));
        t += h;
        rec.push((t, outputs(i)));
    }
    rec
}

/// The held output k at the times 1.00, 1.01, ..., < 4.0 s (the last sample at or before each).
fn resampled(rec: &[(f64, [f64; 5])], k: usize) -> Vec<f64> {
    let mut out = Vec::new();
    let mut j = 0;
    for n in 100..400 {
        let tg = n as f64 * 0.01;
        while j + 1 < rec.len() && rec[j + 1].0 <= tg + 1e-12 {
            j += 1;
        }
        out.push(rec[j].1[k]);
    }
    out
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// A 4 s resonant run cut into regular 10 ms steps and into an irregular seeded sequence of
/// 1e-9 s … 23 ms steps gives the same liquid: RMS Fx and eta over the last 3 s within 5 %, mean
/// Fz within 1 %, and no sample out of family (|Fx|, |eta| below 1.5x the regular run's
/// largest, Fz within 1.5x the regular run's largest deviation from the weight).
#[test]
fn irregular_steps_advance_the_same_liquid_as_regular_steps() {
    let regular = run(&mut draft(), &[0.01; 400]);
    let steps = irregular_steps(4.0, 7);
    let irregular = run(&mut draft(), &steps);
    let fx_max = regular.iter().map(|r| r.1[0].abs()).fold(0.0, f64::max);
    let dfz_max = regular
        .iter()
        .map(|r| (r.1[1] + weight()).abs())
        .fold(0.0, f64::max);
    let eta_max = regular
        .iter()
        .map(|r| r.1[2].abs().max(r.1[4].abs()))
        .fold(0.0, f64::max);
    for (t, o) in &irregular {
        assert!(
            o[0].abs() < 1.5 * fx_max,
            "t = {t} s: Fx = {} N out of family (regular max |Fx| {fx_max} N)",
            o[0]
        );
        assert!(
            (o[1] + weight()).abs() < 1.5 * dfz_max,
            "t = {t} s: Fz = {} N out of family (weight {} N, regular max deviation {dfz_max} N)",
            o[1],
            weight()
        );
        assert!(
            o[2].abs().max(o[4].abs()) < 1.5 * eta_max,
            "t = {t} s: eta {:?} m out of family (regular max {eta_max} m)",
            &o[2..]
        );
    }
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    let (rx, ix) = (rms(&resampled(&regular, 0)), rms(&resampled(&irregular, 0)));
    let (rz, iz) = (
        mean(&resampled(&regular, 1)),
        mean(&resampled(&irregular, 1)),
    );
    let (re, ie) = (rms(&resampled(&regular, 2)), rms(&resampled(&irregular, 2)));
    println!(
        "{} irregular steps: RMS Fx {ix:.3} vs {rx:.3} N, mean Fz {iz:.2} vs {rz:.2} N, RMS eta_left {ie:.5} vs {re:.5} m",
        steps.len()
    );
    assert!(rel(ix, rx) < 0.05, "RMS Fx {ix} vs {rx} N");
    assert!(rel(iz, rz) < 0.01, "mean Fz {iz} vs {rz} N");
    assert!(rel(ie, re) < 0.05, "RMS eta_left {ie} vs {re} m");
    assert!(rx > 1.0, "the run must slosh: RMS Fx {rx} N");
}

/// After 0.2 s at rest one doStep of 1e-14 s (1e-15, 1e-300 s) leaves Fz the weight within 2 %,
/// and the next 0.1 s of 10 ms steps too.
#[test]
fn a_step_far_shorter_than_dt_leaves_the_liquid_at_rest() {
    let mut i = draft();
    for k in 0..20 {
        i.do_step(k as f64 * 0.01, 0.01).unwrap();
    }
    let rest = i.get_state().unwrap();
    for tiny in [1e-14, 1e-15, 1e-300] {
        i.set_state(&rest).unwrap();
        i.do_step(0.2, tiny).unwrap();
        let fz = outputs(&mut i)[1];
        println!(
            "after a {tiny:e} s step: Fz = {fz:.1} N (weight {:.1} N)",
            weight()
        );
        assert!(
            (fz + weight()).abs() < 0.02 * weight(),
            "{tiny:e} s step: Fz = {fz} N"
        );
        let mut t = 0.2 + tiny;
        for _ in 0..10 {
            i.do_step(t, 0.01)
                .unwrap_or_else(|e| panic!("after a {tiny:e} s step: {e}"));
            t += 0.01;
            let fz = outputs(&mut i)[1];
            assert!(
                (fz + weight()).abs() < 0.02 * weight(),
                "{tiny:e} s step, then t = {t} s: Fz = {fz} N"
            );
        }
    }
}

/// No direct feedthrough: ax, az set without a doStep leave Fx, Fz as they were (the
/// modelDescription declares no input dependency of any output).
#[test]
fn inputs_set_without_a_step_leave_the_outputs() {
    let mut i = draft();
    run(&mut i, &[0.01; 5]);
    let before = outputs(&mut i);
    i.set_real(&[AX.vr(), AZ.vr()], &[3.0, -2.0]).unwrap();
    assert_eq!(outputs(&mut i).map(f64::to_bits), before.map(f64::to_bits));
    let xml = TunedLiquidDamper::model_description_xml();
    let outputs_block = &xml[xml.find("<Outputs>").unwrap()..xml.find("</Outputs>").unwrap()];
    assert!(
        outputs_block
            .lines()
            .filter(|l| l.contains("<Unknown"))
            .all(|l| l.contains(r#"dependencies="""#))
            && outputs_block.matches("<Unknown").count() == 6,
        "outputs must declare no direct dependency: {outputs_block}"
    );
}

/// A state saved inside a pending internal step (serialized, restored into a fresh instance)
/// continues to the same bits as the uninterrupted run.
#[test]
fn a_state_saved_inside_an_internal_step_replays_bit_for_bit() {
    let steps = irregular_steps(0.3, 11);
    let cut = steps.len() / 2;
    let t_cut: f64 = steps[..cut].iter().sum();
    let mut a = draft();
    let head = run(&mut a, &steps[..cut]);
    // the cut must fall inside an internal step (dt = 1 ms) for the test to mean anything
    assert!((t_cut / 1e-3 - (t_cut / 1e-3).round()).abs() > 1e-3);
    let bytes = a.get_state().unwrap().to_bytes();
    let tail = |i: &mut Instance| {
        let mut t = t_cut;
        let mut rec = Vec::new();
        for &h in &steps[cut..] {
            i.set_real(&[AX.vr()], &[ax(t)]).unwrap();
            i.do_step(t, h).unwrap();
            t += h;
            rec.push(outputs(i).map(f64::to_bits));
        }
        rec
    };
    let straight = tail(&mut a);
    let mut b = draft();
    b.set_state(&Instance::state_from_bytes(&bytes).unwrap())
        .unwrap();
    assert_eq!(tail(&mut b), straight);
    assert!(!head.is_empty());
}

/// A doStep whose internal steps exceed the bound of one doStep (1e9 fluid-particle steps) is
/// refused at once with fmi2Error naming communicationStepSize, dt and the bound, instead of
/// running for hours (dt = 1e-9 s: a 0.01 s doStep is 1e7 internal steps); the instance goes on
/// with shorter steps.
#[test]
fn a_do_step_beyond_the_step_bound_is_refused_at_once() {
    let mut i = Instance::new("tiny-dt", None, None, false);
    i.set_real(&[DP.vr(), DT.vr()], &[0.014, 1e-9]).unwrap();
    // from the lattice, to keep the test short (the default start would settle at the stable step)
    i.set_string(&[SCENE.vr()], &["[initial]\nsettle = 0.0\n".into()])
        .unwrap();
    i.enter_initialization().unwrap();
    i.exit_initialization().unwrap();
    let started = std::time::Instant::now();
    let e = i.do_step(0.0, 0.01).unwrap_err();
    assert!(
        started.elapsed().as_secs_f64() < 1.0,
        "refused before any work"
    );
    for needle in [
        "communicationStepSize = 0.01 s",
        "10000000 internal steps",
        "dt = 1e-9 s",
        "at most",
    ] {
        assert!(e.contains(needle), "{needle} missing in: {e}");
    }
    println!("{e}");
    i.do_step(0.0, 1e-7).unwrap();
    i.do_step(1e-7, 1e-7).unwrap();
    let fz = outputs(&mut i)[1];
    assert!((fz + weight()).abs() < 0.02 * weight(), "Fz = {fz} N");
}

/// A host's tiny dt with the default equilibrium start: settling 8 s at dt = 5e-6 s would be
/// 1.6e6 steps of 2 346 particles, 3.8e9 particle steps, beyond the start's cost bound, so the
/// liquid at rest settles at the tank's stable step instead; the run then steps at 5e-6 s from
/// that arrangement and stays at rest: every probe within 0.05 dp of 0 (the issue's gauge
/// criterion), Fz within 1 % of the weight, over 10 ms (2 000 internal steps).
#[test]
fn a_tiny_dt_starts_from_the_settled_liquid_at_rest() {
    let mut i = Instance::new("tiny-dt-settled", None, None, false);
    i.set_real(&[DT.vr()], &[5e-6]).unwrap();
    i.enter_initialization().unwrap();
    i.exit_initialization().unwrap();
    let dp = 0.007;
    let mut worst: f64 = 0.0;
    for k in 0..10 {
        i.do_step(k as f64 * 1e-3, 1e-3).unwrap();
        let [_, fz, etas @ ..] = outputs(&mut i);
        assert!(
            (fz + weight()).abs() < 0.01 * weight(),
            "Fz = {fz} N at step {k}"
        );
        worst = etas.iter().fold(worst, |w, e| w.max(e.abs()));
    }
    println!(
        "largest |eta| at rest: {worst:.2e} m ({:.4} dp)",
        worst / dp
    );
    assert!(worst < 0.05 * dp, "a probe read {worst} m at rest");
}

/// A host stepping on multiples of dt, or cutting an internal step into pieces with one input
/// value held over them, drives each internal step with exactly that value: 10 ms doSteps,
/// 1 ms doSteps and 0.4 + 0.6 ms doSteps with ax held per 10 ms give the same bits.
#[test]
fn one_value_held_over_an_internal_step_is_used_exactly() {
    let cuts: [&[f64]; 3] = [&[0.01], &[1e-3; 10], &[0.4e-3, 0.6e-3]];
    let runs: Vec<Vec<[u64; 5]>> = cuts
        .iter()
        .map(|cut| {
            let mut i = draft();
            let mut rec = Vec::new();
            for n in 0..50 {
                let t0 = n as f64 * 0.01;
                i.set_real(&[AX.vr()], &[ax(t0)]).unwrap();
                let per = (0.01 / cut.iter().sum::<f64>()).round() as usize;
                let mut t = t0;
                for &h in cut.iter().cycle().take(per * cut.len()) {
                    i.do_step(t, h).unwrap();
                    t += h;
                }
                rec.push(outputs(&mut i).map(f64::to_bits));
            }
            rec
        })
        .collect();
    assert_eq!(runs[0], runs[1]);
    assert_eq!(runs[0], runs[2]);
}
