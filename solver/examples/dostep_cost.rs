//! What a co-simulation step costs beyond the SPH step, measured in one process: T3 at defaults
//! under resonant sine base motion, the forms alternating in blocks of 50 steps on one solver
//! (so a drifting machine speed falls on all of them alike), the median step time of each.
//!
//! ```text
//! cargo run --release -p tld-solver --example dostep_cost -- [BLOCKS]
//! RAYON_NUM_THREADS=2 TLD_STEP_THREADS=all cargo run --release -p tld-solver --example dostep_cost
//! ```
//!
//! The forms: `Solver::step` (the bare SPH step); `Solver::advance` by one dt (the FMU's doStep:
//! the snapshot that lets the call be redone with a halved step, gathered by the step's
//! finishing pass at two threads, then the step); the same followed by
//! `Solver::probe_elevations`, the probes' columns gathered by a pass over every particle; the
//! same followed by `Solver::probe_elevations_into`, the columns gathered from the probes'
//! candidate lists (the FMU's doStep after which the host reads the wave heights). Printed:
//! each median in µs and its ratio to the bare step, the median of the last form's read alone
//! and how often its candidate lists were rebuilt. Default 40 blocks of each form.

use std::time::Instant;
use tld_solver::{BaseAccel, Scene, Solver};

/// Steps per block of one form.
const BLOCK: usize = 50;

fn main() {
    let blocks: usize = std::env::args()
        .nth(1)
        .map_or(40, |a| a.parse().expect("BLOCKS: a whole number"));
    let scene = Scene::t3_with_screens();
    let mut s = Solver::new(&scene).expect("the T3 scene");
    let dt = s.dt();
    let (l, h, g) = (scene.tank.length, scene.tank.depth, scene.liquid.g);
    let k = std::f64::consts::PI / l;
    let w = (g * k * (k * h).tanh()).sqrt();
    let amplitude = 0.005 * l * w * w;
    let accel = |t: f64| BaseAccel {
        ax: amplitude * (w * t).sin(),
        az: 0.0,
    };
    for _ in 0..200 {
        let t = s.time();
        s.advance(dt, accel(t)).expect("warm-up step");
    }
    let names = [
        "step",
        "advance (snapshot + step)",
        "advance + probes, every particle",
        "advance + probes, candidates",
    ];
    let mut eta = Vec::new();
    let mut reads = Vec::new();
    let mut times: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let mut heights = 0.0;
    for b in 0..blocks * names.len() {
        let form = b % names.len();
        for _ in 0..BLOCK {
            let t = s.time();
            let t0 = Instant::now();
            match form {
                0 => s.step(dt, accel(t)).expect("step"),
                1 => {
                    s.advance(dt, accel(t)).expect("advance");
                }
                2 => {
                    s.advance(dt, accel(t)).expect("advance");
                    heights += s.probe_elevations().iter().sum::<f64>();
                }
                _ => {
                    s.advance(dt, accel(t)).expect("advance");
                    let read = Instant::now();
                    s.probe_elevations_into(&mut eta);
                    reads.push(read.elapsed().as_secs_f64() * 1e6);
                    heights += eta.iter().sum::<f64>();
                }
            }
            times[form].push(t0.elapsed().as_secs_f64() * 1e6);
        }
    }
    assert!(heights.is_finite(), "wave heights");
    let medians: Vec<f64> = times
        .iter_mut()
        .map(|v| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        })
        .collect();
    println!(
        "T3 at defaults, {} fluid particles, {} threads, {} steps of each form:",
        s.n_fluid(),
        rayon::current_num_threads(),
        blocks * BLOCK
    );
    for (name, m) in names.iter().zip(&medians) {
        println!("  {name:<32} {m:8.1} us per step  x{:.3}", m / medians[0]);
    }
    reads.sort_by(f64::total_cmp);
    println!(
        "  the read from the candidates alone: {:.1} us; their lists built {} times in {} reads",
        reads[reads.len() / 2],
        s.probe_candidate_builds(),
        reads.len()
    );
}
