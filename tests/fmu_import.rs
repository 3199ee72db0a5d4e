//! The packaged `TunedLiquidDamper.fmu` loaded with the `fmi` crate's importer (rust-fmi), as a
//! host would (docs/fmu.md): rest state, state save/restore and serialization replay,
//! reset, independent instances, wrong call order. Coarse particles (dp = 14 mm) keep it fast:
//! physics accuracy is not the point here.

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::{FmiImport, FmiStatus};
use std::collections::HashMap;

mod fmu_support;

struct Host {
    import: Fmi2Import,
    vr: HashMap<String, u32>,
}

impl Host {
    fn load() -> Host {
        let import: Fmi2Import = fmi::import::from_path(fmu_support::fmu()).expect("import FMU");
        let vr = import
            .model_description()
            .model_variables
            .variables
            .iter()
            .map(|v| (v.name.clone(), v.value_reference))
            .collect();
        Host { import, vr }
    }

    fn vr(&self, name: &str) -> u32 {
        self.vr[name]
    }

    /// Instantiate and initialise with coarse numerics (plus extra Real parameters).
    fn instance(&self, name: &str, extra: &[(&str, f64)]) -> InstanceCS {
        let mut i = self
            .import
            .instantiate_cs(name, false, true)
            .expect("instantiate");
        self.init(&mut i, extra);
        i
    }

    fn init(&self, i: &mut InstanceCS, extra: &[(&str, f64)]) {
        i.setup_experiment(None, 0.0, None).expect("setup");
        i.enter_initialization_mode().expect("enter init");
        let mut params = vec![("dp", 0.014), ("dt", 1.0e-3)];
        params.extend_from_slice(extra);
        let vrs: Vec<u32> = params.iter().map(|(n, _)| self.vr(n)).collect();
        let vals: Vec<f64> = params.iter().map(|(_, v)| *v).collect();
        i.set_real(&vrs, &vals).expect("set parameters");
        i.exit_initialization_mode().expect("exit init");
    }

    fn outputs(&self, i: &mut InstanceCS) -> [f64; 6] {
        let vrs: Vec<u32> = [
            "Fx",
            "Fz",
            "eta_left",
            "eta_center",
            "eta_right",
            "fluid_inside",
        ]
        .iter()
        .map(|n| self.vr(n))
        .collect();
        let mut out = [0.0; 6];
        i.get_real(&vrs, &mut out).expect("get outputs");
        out
    }

    /// Drive with ax = 0.5 sin(2 pi 0.6 t) from t0 for n steps of h; outputs after each step.
    fn drive(&self, i: &mut InstanceCS, t0: f64, n: usize, h: f64) -> Vec<[f64; 6]> {
        let mut rec = Vec::with_capacity(n);
        for k in 0..n {
            let t = t0 + k as f64 * h;
            let ax = 0.5 * (2.0 * std::f64::consts::PI * 0.6 * t).sin();
            i.set_real(&[self.vr("ax")], &[ax]).expect("set ax");
            i.do_step(t, h, true).expect("doStep");
            rec.push(self.outputs(i));
        }
        rec
    }
}

fn bits(rec: &[[f64; 6]]) -> Vec<u64> {
    rec.iter().flatten().map(|x| x.to_bits()).collect()
}

#[test]
fn two_seconds_at_rest_keep_the_weight() {
    let host = Host::load();
    let mut i = host.instance("rest", &[]);
    let weight = -1000.0 * 9.81 * 0.119 * 0.966 * 0.966;
    let o = host.outputs(&mut i);
    assert_eq!(o[0], 0.0, "Fx at t = 0");
    assert!(
        (o[1] / weight - 1.0).abs() < 1e-3,
        "Fz at t = 0: {} vs {weight}",
        o[1]
    );
    assert!(
        o[2..5].iter().all(|e| e.abs() < 2e-3),
        "etas at t = 0: {o:?}"
    );
    assert_eq!(o[5], 1.0);
    let h = 0.01;
    let mut sum = 0.0;
    let n = 200;
    for k in 0..n {
        i.do_step(k as f64 * h, h, true).expect("doStep");
        let o = host.outputs(&mut i);
        assert!(o.iter().all(|x| x.is_finite()));
        sum += o[1];
    }
    let mean = sum / n as f64;
    assert!(
        (mean / weight - 1.0).abs() < 0.01,
        "mean Fz over 2 s = {mean} N, weight {weight} N"
    );
    let o = host.outputs(&mut i);
    assert_eq!(o[5], 1.0, "fluid left the tank at rest");
    i.terminate().expect("terminate");
}

#[test]
fn get_set_state_replays_bit_identically() {
    let host = Host::load();
    let mut i = host.instance("replay", &[]);
    host.drive(&mut i, 0.0, 10, 0.01);
    let s = i.get_fmu_state().expect("get state");
    let first = host.drive(&mut i, 0.1, 10, 0.01);
    i.set_fmu_state(&s).ok().expect("set state");
    let again = host.drive(&mut i, 0.1, 10, 0.01);
    assert_eq!(bits(&first), bits(&again));
    assert!(
        first.iter().any(|o| o[0] != 0.0),
        "the sine drive should move the liquid"
    );
}

#[test]
fn serialized_state_restores_into_a_fresh_instance() {
    let host = Host::load();
    let mut a = host.instance("a", &[]);
    host.drive(&mut a, 0.0, 8, 0.0125);
    let s = a.get_fmu_state().expect("get state");
    let bytes = a.serialize_fmu_state(&s).expect("serialize");
    let expect = host.drive(&mut a, 0.1, 10, 0.01);

    let mut b = host.instance("b", &[]);
    let sb = b.deserialize_fmu_state(&bytes).expect("deserialize");
    b.set_fmu_state(&sb).ok().expect("set state");
    let got = host.drive(&mut b, 0.1, 10, 0.01);
    assert_eq!(bits(&expect), bits(&got));

    // Corrupted bytes are refused, not crashed on.
    let mut bad = bytes.clone();
    bad.truncate(bytes.len() - 3);
    assert!(b.deserialize_fmu_state(&bad).is_err());
    // A state of different parameters is refused.
    let mut c = host.instance("c", &[("h", 0.1)]);
    let sc = c.deserialize_fmu_state(&bytes).expect("deserialize");
    assert!(c.set_fmu_state(&sc).ok().is_err());
}

#[test]
fn reset_returns_to_the_start() {
    let host = Host::load();
    let mut i = host.instance("reset", &[]);
    let at_start = host.outputs(&mut i);
    let run1 = host.drive(&mut i, 0.0, 5, 0.01);
    i.reset().expect("reset");
    // After reset the parameters are back at their start values.
    i.setup_experiment(None, 0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    let mut dp = [0.0];
    i.get_real(&[host.vr("dp")], &mut dp).unwrap();
    assert_eq!(dp[0], 0.007);
    i.set_real(&[host.vr("dp"), host.vr("dt")], &[0.014, 1.0e-3])
        .unwrap();
    i.exit_initialization_mode().unwrap();
    assert_eq!(bits(&[at_start]), bits(&[host.outputs(&mut i)]));
    let run2 = host.drive(&mut i, 0.0, 5, 0.01);
    assert_eq!(bits(&run1), bits(&run2));
}

#[test]
fn two_instances_are_independent() {
    let host = Host::load();
    let mut solo = host.instance("solo", &[]);
    let alone = host.drive(&mut solo, 0.0, 10, 0.01);
    drop(solo);

    let mut a = host.instance("a", &[]);
    let mut b = host.instance("b", &[("h", 0.1)]);
    let mut rec = Vec::new();
    let h = 0.01;
    for k in 0..10 {
        let t = k as f64 * h;
        rec.extend(host.drive(&mut a, t, 1, h));
        b.set_real(&[host.vr("ax")], &[-2.0]).unwrap();
        b.do_step(t, h, true).unwrap();
    }
    assert_eq!(bits(&alone), bits(&rec));
    let ob = host.outputs(&mut b);
    assert!(
        ob[0] > 0.0,
        "b, pushed by ax < 0, should see Fx > 0: {ob:?}"
    );
}

#[test]
fn wrong_call_order_and_bad_values_are_rejected() {
    let host = Host::load();
    let mut i = host
        .import
        .instantiate_cs("order", false, true)
        .expect("instantiate");
    assert!(
        i.do_step(0.0, 0.01, true).is_err(),
        "doStep before initialization"
    );
    assert!(i.exit_initialization_mode().is_err(), "exit before enter");
    let mut x = [0.0];
    assert!(
        i.get_real(&[host.vr("Fx")], &mut x).is_err(),
        "get in instantiated mode"
    );
    host.init(&mut i, &[]);
    assert!(i.enter_initialization_mode().is_err(), "enter twice");
    assert!(
        i.set_real(&[host.vr("dp")], &[0.01]).is_err(),
        "fixed parameter after init"
    );
    assert!(
        i.set_real(&[host.vr("Fx")], &[1.0]).is_err(),
        "setting an output"
    );
    assert!(
        i.set_real(&[host.vr("ax")], &[f64::NAN]).is_err(),
        "NaN input"
    );
    assert!(
        i.set_real(&[host.vr("az")], &[f64::INFINITY]).is_err(),
        "Inf input"
    );
    assert!(
        i.set_real(&[999], &[1.0]).is_err(),
        "unknown value reference"
    );
    assert!(
        i.do_step(0.5, 0.01, true).is_err(),
        "communication point discontinuity"
    );
    assert!(i.do_step(0.0, 0.0, true).is_err(), "zero step");
    assert!(i.do_step(0.0, -0.01, true).is_err(), "negative step");
    // The instance is still usable, with variable step sizes.
    i.do_step(0.0, 0.01, true).expect("first step");
    i.do_step(0.01, 0.0025, true).expect("smaller step");
    i.do_step(0.0125, 0.02, true).expect("larger step");
    assert!(host.outputs(&mut i).iter().all(|x| x.is_finite()));
    i.terminate().expect("terminate");
    assert!(
        i.do_step(0.0325, 0.01, true).is_err(),
        "doStep after terminate"
    );
    i.reset().expect("reset after terminate");
}

#[test]
fn invalid_parameters_fail_at_exit_initialization() {
    let host = Host::load();
    let mut i = host
        .import
        .instantiate_cs("bad", false, true)
        .expect("instantiate");
    i.setup_experiment(None, 0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i.set_real(&[host.vr("dp"), host.vr("h")], &[-0.01, 0.5])
        .unwrap();
    i.set_boolean(&[host.vr("ceiling")], &[1]).unwrap();
    assert!(i.exit_initialization_mode().is_err());
    assert!(i.do_step(0.0, 0.01, true).is_err());
    i.reset().expect("reset after the error");
    host.init(&mut i, &[]);
    i.do_step(0.0, 0.01, true)
        .expect("works after reset with valid parameters");
}
