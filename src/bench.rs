//! `tld bench`: wall time per simulated second and particle-steps per second (DESIGN §6),
//! on T3 defaults under resonant sine base motion X0/L = 0.005. Timing lives here, never in tests.

use std::f64::consts::PI;
use std::time::Instant;
use tld_solver::{BaseAccel, Scene, Solver};

/// Result of one benchmark case.
pub struct BenchResult {
    /// Wall seconds per simulated second.
    pub wall_per_sim: f64,
    /// Fluid particle-steps per wall second.
    pub particle_steps_per_s: f64,
}

/// Time `duration` simulated seconds of `scene` at resonance (X0/L = `x0_l`) after a 0.2 s warm-up.
pub fn measure(scene: &Scene, duration: f64, x0_l: f64) -> Result<BenchResult, String> {
    let mut s = Solver::new(scene).map_err(|e| e.to_string())?;
    let t = &scene.tank;
    let w1 = (PI * scene.liquid.g / t.length * (PI * t.depth / t.length).tanh()).sqrt();
    let x0 = x0_l * t.length;
    let accel = |time: f64| BaseAccel { ax: -x0 * w1 * w1 * (w1 * time).sin(), az: 0.0 };
    let dt = s.dt();
    while s.time() < 0.2 {
        let a = accel(s.time());
        s.step(dt, a).map_err(|e| e.to_string())?;
    }
    let (t0, n0) = (Instant::now(), s.steps());
    let tsim0 = s.time();
    while s.time() < tsim0 + duration {
        let a = accel(s.time());
        s.step(dt, a).map_err(|e| e.to_string())?;
    }
    let wall = t0.elapsed().as_secs_f64();
    let steps = (s.steps() - n0) as f64;
    Ok(BenchResult { wall_per_sim: wall / (s.time() - tsim0), particle_steps_per_s: steps * s.n_fluid() as f64 / wall })
}

/// Run `f` inside a rayon pool of `threads` threads.
pub fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool").install(f)
}
