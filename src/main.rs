//! `tld` — command-line front end of the TunedLiquidDamper project: standalone SPH runs,
//! benchmarks, the FMU packager and the structure–TLD co-simulation demo.

mod bench;
mod plot;
mod run;
mod table;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use tld_solver::Scene;

#[derive(Parser)]
#[command(name = "tld", version, about = "Tuned liquid damper: explicit ISPH sloshing tank, FMI 2.0 co-simulation FMU, studies", long_about = None)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a scene standalone with its [excitation]: writes history.csv (t [s], ax, az [m/s2], Fx, Fz [N], eta [m], fluid_inside) and history.svg.
    Run {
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
    },
    /// Build the FMI 2.0 Co-Simulation FMU: writes target/fmu/TunedLiquidDamper.fmu (modelDescription.xml, binaries/linux64/TunedLiquidDamper.so, resources/, documentation/).
    Fmu {
        /// Output directory (default: target/fmu).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Benchmark T3 at defaults under resonant sine base motion X0/L = 0.005: prints wall-s per simulated s and particle-steps/s for 1 and 2 threads.
    Bench {
        /// Simulated seconds timed per case.
        #[arg(long, default_value_t = 5.0)]
        duration: f64,
        /// Scene file (default: T3 with screens at 0.4 L and 0.6 L, the FMU default).
        scene: Option<PathBuf>,
    },
}

fn load_scene(path: &Option<PathBuf>, default: Scene) -> Result<Scene, String> {
    match path {
        Some(p) => Scene::from_file(p),
        None => Ok(default),
    }
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.cmd {
        Cmd::Run { scene, duration, out, output_dt, snapshots } => {
            load_scene(&scene, Scene::default()).and_then(|s| run::run(&s, duration, &out, output_dt, snapshots))
        }
        Cmd::Fmu { out } => {
            let out = out.unwrap_or_else(|| TunedLiquidDamper::package::target_dir().join("fmu"));
            TunedLiquidDamper::package_fmu(&out).map(|p| println!("wrote {}", p.display()))
        }
        Cmd::Bench { duration, scene } => load_scene(&scene, Scene::t3_with_screens()).and_then(|s| {
            println!("T3 benchmark: {} fluid particles, dt = {} s, resonant X0/L = 0.005", tld_solver::Solver::new(&s).map_err(|e| e.to_string())?.n_fluid(), s.numerics.dt);
            println!("{:>8} {:>22} {:>20}", "threads", "wall-s per simulated s", "particle-steps/s");
            for threads in [1, 2] {
                let r = bench::with_threads(threads, || bench::measure(&s, duration, 0.005))?;
                println!("{threads:>8} {:>22.3} {:>20.3e}", r.wall_per_sim, r.particle_steps_per_s);
            }
            Ok(())
        }),
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
