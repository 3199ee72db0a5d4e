//! FMI overhead benchmark: instantiate + initialize at T3 defaults, and the cost of the FMI layer
//! per doStep next to one SPH step.
//!
//! `cargo run --release -p tld-fmu --example fmu_bench [steps]`

use std::time::Instant;
use tld_solver::{BaseAccel, Scene, Solver};
use TunedLiquidDamper::exports::*;
use TunedLiquidDamper::ffi::*;
use TunedLiquidDamper::testing::RawInstance;
use TunedLiquidDamper::vars::{AX, ETA_CENTER, ETA_LEFT, ETA_RIGHT, FLUID_INSIDE, FX, FZ};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

fn main() {
    let steps: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(400);
    let scene = Scene::t3_with_screens();
    let dt = scene.numerics.dt;

    // Instantiate + initialize (T3 defaults: dp = 7 mm, screens at 0.4 L and 0.6 L).
    let mut t_init = Vec::new();
    for _ in 0..7 {
        let t0 = Instant::now();
        let c = RawInstance::initialised(c"bench", &[]);
        t_init.push(t0.elapsed().as_secs_f64());
        drop(c);
    }
    let t0 = Instant::now();
    let mut direct = Solver::new(&scene).unwrap();
    let t_new = t0.elapsed().as_secs_f64();
    println!("instantiate + initialize: median {:.1} ms (Solver::new alone {:.1} ms), {} fluid particles", median(t_init) * 1e3, t_new * 1e3, direct.n_fluid());

    // One SPH step, direct, vs one FMI round trip (SetReal ax, DoStep of one dt, GetReal Fx Fz).
    let instance = RawInstance::initialised(c"bench", &[]);
    let c = instance.component();
    // the timed loops call the exports directly: the FMI layer is what they measure
    let (vax, vfx, vfz) = (AX.0, FX.0, FZ.0);
    let all = [FX, FZ, ETA_LEFT, ETA_CENTER, ETA_RIGHT, FLUID_INSIDE].map(|v| v.0);
    let ax = |k: usize| 0.3 * (k as f64 * dt * 2.0 * std::f64::consts::PI * 0.55).sin();
    let mut t_direct = Vec::new();
    let mut t_fmi = Vec::new();
    let mut out = [0.0; 6];
    // Blocks of 50 steps each, alternating, so both see the same machine state.
    for block in 0..steps / 50 {
        for k in block * 50..(block + 1) * 50 {
            let t0 = Instant::now();
            direct
                .advance(dt, BaseAccel { ax: ax(k), az: 0.0 })
                .unwrap();
            std::hint::black_box(direct.force());
            t_direct.push(t0.elapsed().as_secs_f64());
        }
        for k in block * 50..(block + 1) * 50 {
            let t0 = Instant::now();
            unsafe {
                fmi2SetReal(c, &vax, 1, &ax(k));
                assert_eq!(fmi2DoStep(c, k as f64 * dt, dt, 1), FMI2_OK);
                fmi2GetReal(c, [vfx, vfz].as_ptr(), 2, out.as_mut_ptr());
            }
            t_fmi.push(t0.elapsed().as_secs_f64());
        }
    }
    let steps = steps / 50 * 50;
    let (d, f) = (median(t_direct), median(t_fmi));
    println!(
        "one SPH step (dt = {dt} s): direct {:.3} ms, through FMI {:.3} ms (median of {steps})",
        d * 1e3,
        f * 1e3
    );

    // The FMI layer alone: the same calls with the solver step taken out.
    let n = 100_000;
    let t0 = Instant::now();
    for k in 0..n {
        unsafe {
            fmi2SetReal(c, &vax, 1, &ax(k));
            fmi2GetReal(c, [vfx, vfz].as_ptr(), 2, out.as_mut_ptr());
        }
    }
    let layer = t0.elapsed().as_secs_f64() / n as f64;
    println!(
        "FMI layer per doStep (SetReal + GetReal Fx, Fz): {:.2} us = {:.3} % of one SPH step",
        layer * 1e6,
        100.0 * layer / d
    );
    let mut t_with_eta = Vec::new();
    for k in steps..steps + 50 {
        let t0 = Instant::now();
        unsafe {
            assert_eq!(fmi2DoStep(c, k as f64 * dt, dt, 1), FMI2_OK);
            fmi2GetReal(c, all.as_ptr(), all.len(), out.as_mut_ptr());
        }
        t_with_eta.push(t0.elapsed().as_secs_f64());
    }
    let with_eta = median(t_with_eta);
    println!(
        "one step + all six outputs (probes D14 evaluated lazily on GetReal): {:.3} ms, i.e. the eta probes cost {:.3} ms per read",
        with_eta * 1e3,
        (with_eta - f) * 1e3
    );
    let _ = std::io::Write::flush(&mut std::io::stdout());
}
