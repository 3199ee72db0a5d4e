//! `tld run`.

use clap::Args;
use std::path::PathBuf;
use tld::run::RunOptions;
use tld_solver::Scene;

#[derive(Args)]
pub struct RunArgs {
    /// Scene file (TOML); see docs/scene.md. Omit for the T3 defaults.
    scene: Option<PathBuf>,
    /// Simulated duration in s (default: the scene's excitation.duration).
    #[arg(long)]
    duration: Option<f64>,
    /// Output directory.
    #[arg(long, default_value = "out/run")]
    out: PathBuf,
    /// Output interval of the CSV in s.
    #[arg(long, default_value_t = 0.01)]
    output_dt: f64,
    /// Write particle snapshots (x, z, u, w, p) every this many simulated s (0 = none).
    #[arg(long, default_value_t = 0.0)]
    snapshots: f64,
}

pub fn main(a: RunArgs) -> Result<(), String> {
    let scene = super::load_scene(&a.scene, Scene::default())?;
    let o = RunOptions {
        duration: a.duration,
        out: a.out,
        output_dt: a.output_dt,
        snapshots: a.snapshots,
    };
    let pb = tld::progress::bar(o.duration.unwrap_or(scene.excitation.duration), "run");
    let r = tld::run::run(&scene, &o, &pb);
    pb.finish_and_clear();
    let r = r?;
    println!(
        "ran {} s simulated in {:.1} s wall ({:.3} wall-s per simulated s); fluid_inside = {:.4}; {} steps refined at the time-step limit; wrote {}/history.csv and history.svg",
        r.duration,
        r.wall,
        r.wall / r.duration,
        r.fluid_inside,
        r.refinements,
        o.out.display()
    );
    Ok(())
}
