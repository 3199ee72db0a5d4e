//! `tld bench`.

use clap::Args;
use std::path::PathBuf;
use tld::bench;
use tld_solver::{Scene, Solver};

#[derive(Args)]
pub struct BenchArgs {
    /// Simulated seconds timed per case.
    #[arg(long, default_value_t = 5.0)]
    duration: f64,
    /// Scene file (default: T3 with screens at 0.4 L and 0.6 L, the FMU default).
    scene: Option<PathBuf>,
    /// Instead: the cost of each effect on/off (docs/performance.md), wall-s per simulated s, 2
    /// threads.
    #[arg(long)]
    effects: bool,
    /// Instead: through the packaged FMU at its defaults (rebuilt if stale), one fmi2DoStep per
    /// SPH step; threads = RAYON_NUM_THREADS or all cores.
    #[arg(long, conflicts_with_all = ["effects", "scene"])]
    fmu: bool,
}

pub fn main(a: BenchArgs) -> Result<(), String> {
    if a.effects {
        println!(
            "{:<80} {:>8}",
            "T3 effect (resonant X0/L = 0.005, 2 threads)", "wall-s/s"
        );
        for case in bench::effect_cases() {
            let r = case.measure(a.duration)?;
            println!("{:<80} {:>8.3}", case.name, r.wall_per_sim);
        }
        return Ok(());
    }
    if a.fmu {
        let (r, n) = bench::measure_fmu(a.duration, 0.005)?;
        let threads = std::env::var("RAYON_NUM_THREADS").unwrap_or_else(|_| {
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            format!("all cores ({cores})")
        });
        println!(
            "T3 through the FMU: {n} fluid particles, dt = 5e-4 s, one doStep per SPH step, resonant X0/L = 0.005, threads = {threads}"
        );
        println!(
            "wall-s per simulated s {:.3}, particle-steps/s {:.3e}",
            r.wall_per_sim, r.particle_steps_per_s
        );
        return Ok(());
    }
    let s = super::load_scene(&a.scene, Scene::t3_with_screens())?;
    println!(
        "T3 benchmark: {} fluid particles, dt = {} s, resonant X0/L = 0.005",
        Solver::new(&s).map_err(|e| e.to_string())?.n_fluid(),
        s.numerics.dt
    );
    println!(
        "{:>8} {:>22} {:>20}",
        "threads", "wall-s per simulated s", "particle-steps/s"
    );
    for threads in [1, 2] {
        let r = bench::with_threads(threads, || bench::measure(&s, a.duration, 0.005))?;
        println!(
            "{threads:>8} {:>22.3} {:>20.3e}",
            r.wall_per_sim, r.particle_steps_per_s
        );
    }
    Ok(())
}
