//! What a co-simulation step costs beyond the SPH step, and what two threads buy over one,
//! measured in one process: T3 at defaults under resonant sine base motion, the forms
//! alternating in blocks of 50 steps on one solver (so a drifting machine speed falls on all of
//! them alike), the median step time of each. The steps run as the FMU's do: on the calling
//! thread as worker 0 of a pool of `RAYON_NUM_THREADS` threads (else one per core).
//!
//! ```text
//! cargo run --release -p tld-solver --example dostep_cost -- [BLOCKS]
//! RAYON_NUM_THREADS=2 TLD_STEP_THREADS=all cargo run --release -p tld-solver --example dostep_cost
//! RAYON_NUM_THREADS=2 cargo run --release -p tld-solver --example dostep_cost -- widths [BLOCKS]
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
//!
//! With `widths`: `Solver::step` on every thread of the pool (`ThreadPolicy::All`) and on one
//! (`ThreadPolicy::One`), alternating; printed: the median and the mean step of each (the mean
//! counts the steps that stall on a descheduled thread and the candidate rebuilds) and how many
//! times faster the pool's threads are.

use std::time::Instant;
use tld_solver::{BaseAccel, Scene, Solver, ThreadPolicy};

/// Steps per block of one form.
const BLOCK: usize = 50;

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let widths = args.first().is_some_and(|a| a == "widths");
    if widths {
        args.remove(0);
    }
    let blocks: usize = args
        .first()
        .map_or(40, |a| a.parse().expect("BLOCKS: a whole number"));
    let mut pool = rayon::ThreadPoolBuilder::new().use_current_thread();
    if let Some(n) = std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        pool = pool.num_threads(n);
    }
    let pool = pool.build().expect("thread pool");
    pool.install(|| {
        let (mut s, accel) = resonant_t3();
        if widths {
            two_threads_against_one(&mut s, &accel, blocks);
        } else {
            co_simulation_step(&mut s, &accel, blocks);
        }
    });
}

/// The solver of T3 at defaults after 200 steps of resonant sway X0/L = 0.005, and that sway's
/// base acceleration at time t.
fn resonant_t3() -> (Solver, impl Fn(f64) -> BaseAccel) {
    let scene = Scene::t3_with_screens();
    let mut s = Solver::new(&scene).expect("the T3 scene");
    let dt = s.dt();
    let (l, h, g) = (scene.tank.length, scene.tank.depth, scene.liquid.g);
    let k = std::f64::consts::PI / l;
    let w = (g * k * (k * h).tanh()).sqrt();
    let amplitude = 0.005 * l * w * w;
    let accel = move |t: f64| BaseAccel {
        ax: amplitude * (w * t).sin(),
        az: 0.0,
    };
    for _ in 0..200 {
        let t = s.time();
        s.advance(dt, accel(t)).expect("warm-up step");
    }
    (s, accel)
}

/// The median of `v` (sorted in place).
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The co-simulation step's forms against the bare step (see the module docs).
fn co_simulation_step(s: &mut Solver, accel: &impl Fn(f64) -> BaseAccel, blocks: usize) {
    let dt = s.dt();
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
    let medians: Vec<f64> = times.iter_mut().map(|v| median(v)).collect();
    println!(
        "T3 at defaults, {} fluid particles, {} threads, {} steps of each form:",
        s.n_fluid(),
        rayon::current_num_threads(),
        blocks * BLOCK
    );
    for (name, m) in names.iter().zip(&medians) {
        println!("  {name:<32} {m:8.1} us per step  x{:.3}", m / medians[0]);
    }
    let n = reads.len();
    println!(
        "  the read from the candidates alone: {:.1} us; their lists built {} times in {n} reads",
        median(&mut reads),
        s.probe_candidate_builds(),
    );
}

/// `Solver::step` on the pool's threads and on one, alternating (see the module docs).
fn two_threads_against_one(s: &mut Solver, accel: &impl Fn(f64) -> BaseAccel, blocks: usize) {
    let dt = s.dt();
    let forms = [
        ("every thread of the pool", ThreadPolicy::All),
        ("one thread", ThreadPolicy::One),
    ];
    let mut times: Vec<Vec<f64>> = vec![Vec::new(); forms.len()];
    for b in 0..blocks * forms.len() {
        let form = b % forms.len();
        s.set_thread_policy(forms[form].1);
        for _ in 0..BLOCK {
            let t = s.time();
            let t0 = Instant::now();
            s.step(dt, accel(t)).expect("step");
            times[form].push(t0.elapsed().as_secs_f64() * 1e6);
        }
    }
    println!(
        "T3 at defaults, {} fluid particles, a pool of {} threads, {} steps of each width:",
        s.n_fluid(),
        rayon::current_num_threads(),
        blocks * BLOCK
    );
    let mut stats = Vec::new();
    for ((name, _), v) in forms.iter().zip(&mut times) {
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let m = median(v);
        println!("  {name:<26} median {m:8.1} us per step, mean {mean:8.1} us");
        stats.push((m, mean));
    }
    let ((m_all, mean_all), (m_one, mean_one)) = (stats[0], stats[1]);
    println!(
        "  the pool's threads are {:.2} times as fast as one (median step), {:.2} times (mean step)",
        m_one / m_all,
        mean_one / mean_all
    );
}
