//! `tld` — command-line front end of the TunedLiquidDamper project: standalone SPH runs,
//! benchmarks, the FMU packager and the structure–TLD co-simulation demo.

mod bench;
mod cosim_cmd;
mod demo;
mod fmu_host;
mod plot;
mod run;
mod soak;
mod study;
mod sweep;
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
    /// Accuracy–cost study (DESIGN §7): dp x dt grid on T3 — (a) free-sloshing period vs eq. 2.24, (b) a resonant sweep point vs the finest run, (c) SDOF–TLD RMS displacement vs the finest run; appends to OUT/accuracy-cost.csv, writes a markdown table and a Pareto plot (error vs wall-s per simulated s).
    Study {
        /// Particle spacings (m), comma separated.
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "0.014,0.01,0.007,0.005,0.0035"
        )]
        dp: Vec<f64>,
        /// Time steps (s), comma separated.
        #[arg(long, value_delimiter = ',', default_value = "0.001,0.0005,0.00025")]
        dt: Vec<f64>,
        /// Output directory.
        #[arg(long, default_value = "docs/accuracy-cost")]
        out: PathBuf,
        /// Only rebuild the table and plot from the existing CSV.
        #[arg(long)]
        report_only: bool,
    },
    /// Benchmark T3 at defaults under resonant sine base motion X0/L = 0.005: prints wall-s per simulated s and particle-steps/s for 1 and 2 threads.
    Bench {
        /// Simulated seconds timed per case.
        #[arg(long, default_value_t = 5.0)]
        duration: f64,
        /// Scene file (default: T3 with screens at 0.4 L and 0.6 L, the FMU default).
        scene: Option<PathBuf>,
        /// Instead: the cost of each effect on/off (DESIGN §4), wall-s per simulated s, 2 threads.
        #[arg(long)]
        effects: bool,
        /// Instead: through the packaged FMU at its defaults (rebuilt if stale), one fmi2DoStep per
        /// SPH step; threads = RAYON_NUM_THREADS or all cores.
        #[arg(long, conflicts_with_all = ["effects", "scene"])]
        fmu: bool,
    },
    /// Main job: package the FMU, couple the thesis's 'Random' SDOF structure (Table 3.1) to the T3 TLD through it under sigma_F = 165 N band-limited white noise; prints RMS/peak, zeta_eff (eq. 5.11), wall time; writes out/demo/history.csv, maf.csv (squared MAF: eq. 3.17, H1, bare, linear mechanical model), maf.svg, history.svg.
    Demo {
        /// Simulated duration in s (the solver costs ~1-2 wall-s per simulated s at T3 defaults).
        #[arg(long, default_value_t = 120.0)]
        duration: f64,
        /// Communication step in s (default = SPH dt: the preset's dt, else 5e-4 s).
        #[arg(long)]
        step: Option<f64>,
        /// Force RMS sigma_F in N.
        #[arg(long, default_value_t = 165.0)]
        sigma: f64,
        /// Seed of the noise phases.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// FMU accuracy preset: draft, standard, fine or accurate (default: FMU defaults dp = 7 mm, dt = 5e-4 s).
        #[arg(long)]
        preset: Option<String>,
        /// Seconds skipped by the statistics (default 15 % of the record).
        #[arg(long)]
        skip: Option<f64>,
        /// Output directory.
        #[arg(long, default_value = "out/demo")]
        out: PathBuf,
    },
    /// Co-simulate any structure/excitation/TLD combination through the FMU from a TOML file ([structure], [excitation], [tld], duration, comm_step, out); see examples/cosim_*.toml.
    Cosim {
        /// Co-simulation scene (TOML).
        scene: PathBuf,
        /// Re-package the FMU even if target/fmu/TunedLiquidDamper.fmu exists.
        #[arg(long)]
        rebuild: bool,
    },
    /// Frequency sweep under sinusoidal base displacement X0 sin(beta w1 t) (thesis §2.4, eq. 2.24-2.27): writes sweep.csv, mech.csv and sweep.svg (SPH beside the mechanical model).
    Sweep {
        /// Scene file (TOML). Omit for T3 with screens at 0.4 L and 0.6 L.
        scene: Option<PathBuf>,
        /// Base displacement amplitude X0 in m.
        #[arg(long)]
        x0: f64,
        /// Frequency ratios beta = w/w1: LO:HI:N, a comma list or one value.
        #[arg(long, default_value = "0.8:1.2:41")]
        beta: String,
        /// Simulated seconds per frequency.
        #[arg(long, default_value_t = 120.0)]
        duration: f64,
        /// Low-pass cut-off in Hz before peak picking (0 = none).
        #[arg(long, default_value_t = 5.0)]
        lowpass: f64,
        /// Fraction of each run (at its end) averaged as steady state.
        #[arg(long, default_value_t = 0.5)]
        steady: f64,
        /// Write histories/beta_*.csv (t, ax, Fx, Fs, eta, per-screen forces) per frequency.
        #[arg(long)]
        histories: bool,
        /// Odd modes of the overlaid mechanical model (1 = equivalent mechanical model).
        #[arg(long, default_value_t = 1)]
        modes: usize,
        /// Output directory.
        #[arg(long, default_value = "out/sweep")]
        out: PathBuf,
    },
    /// Linear equivalent mechanical model (Tait 2008) response to X0 sin(beta w1 t): prints and writes mech.csv, mech.svg.
    Mech {
        /// Scene file (TOML). Omit for T3 with screens.
        scene: Option<PathBuf>,
        /// Base displacement amplitude X0 in m.
        #[arg(long)]
        x0: f64,
        /// Frequency ratios: LO:HI:N, a comma list or one value.
        #[arg(long, default_value = "0.8:1.2:41")]
        beta: String,
        /// Odd modes (1 = equivalent mechanical model).
        #[arg(long, default_value_t = 1)]
        modes: usize,
        /// Output directory.
        #[arg(long, default_value = "out/mech")]
        out: PathBuf,
    },
    /// Containment soak (D15, DESIGN V10, thesis §4.4): the 'Random' SDOF structure + T3 TLD (screens 0.4 L, 0.6 L) under band-limited white noise for a long record, once per containment method, driving the solver directly (no FMU); writes OUT/soak.csv (t [s], fluid_inside per method), OUT/soak.svg and OUT/summary.md (particles lost, reflections, RMS X, wall time, the command line). A method that fails (StepError) is recorded with its time and message; the others still run.
    Soak {
        /// Simulated seconds per method (the thesis: 3.75 h = 13 500 s).
        #[arg(long, default_value_t = 1800.0)]
        duration: f64,
        /// Containment methods, comma separated: bare (q_b = 2.0, Adami walls alone), muta (q_b = 1.0), reflection (q_b = 2.0 + reflection), muta+reflection (q_b = 1.0 + reflection: the product default), buffer (q_b = 2.0 + buffer zone), layers4 (q_b = 2.0, four wall layers).
        #[arg(
            long,
            value_enum,
            value_delimiter = ',',
            default_value = "bare,muta,reflection,muta+reflection,buffer"
        )]
        methods: Vec<soak::Method>,
        /// Force RMS sigma_F in N (band 0.2-1.2 Hz).
        #[arg(long, default_value_t = 300.0)]
        sigma: f64,
        /// Seed of the noise phases.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Accuracy preset: draft (dp 10 mm, dt 1 ms), standard (7 mm, 0.5 ms) or fine (5 mm, 0.5 ms); the communication step is its dt.
        #[arg(long, default_value = "draft")]
        preset: String,
        /// Sampling interval of fluid_inside in simulated s.
        #[arg(long, default_value_t = 1.0)]
        sample: f64,
        /// Simulated seconds skipped by the RMS values (default 15 % of the record).
        #[arg(long)]
        skip: Option<f64>,
        /// Methods run at once, each on its own thread of a pool of this size (1 = one after another; the machine has 2 cores).
        #[arg(long, default_value_t = 1)]
        jobs: usize,
        /// Output directory.
        #[arg(long, default_value = "docs/containment-soak")]
        out: PathBuf,
    },
    /// Normalised error (eq. 2.28) of sweep curve A against reference curve B (CSV from sweep or mech).
    Compare {
        /// Model curve (CSV).
        a: PathBuf,
        /// Reference curve (CSV).
        b: PathBuf,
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
        Cmd::Run {
            scene,
            duration,
            out,
            output_dt,
            snapshots,
        } => load_scene(&scene, Scene::default())
            .and_then(|s| run::run(&s, duration, &out, output_dt, snapshots).map(|_| ())),
        Cmd::Fmu { out } => {
            let out = out.unwrap_or_else(|| TunedLiquidDamper::package::target_dir().join("fmu"));
            TunedLiquidDamper::package_fmu(&out).map(|p| println!("wrote {}", p.display()))
        }
        Cmd::Study {
            dp,
            dt,
            out,
            report_only,
        } => {
            if report_only {
                study::report(&out.join("accuracy-cost.csv"), &out)
            } else {
                study::accuracy(&dp, &dt, &out)
            }
        }
        Cmd::Bench {
            duration,
            effects: true,
            ..
        } => {
            println!(
                "{:<80} {:>8}",
                "T3 effect (resonant X0/L = 0.005, 2 threads)", "wall-s/s"
            );
            bench::effects(duration).map(|_| ())
        }
        Cmd::Bench {
            duration,
            fmu: true,
            ..
        } => bench::measure_fmu(duration, 0.005).map(|(r, n)| {
            let threads = std::env::var("RAYON_NUM_THREADS")
                .unwrap_or_else(|_| format!("all cores ({})", num_cpus()));
            println!(
                "T3 through the FMU: {n} fluid particles, dt = 5e-4 s, one doStep per SPH step, resonant X0/L = 0.005, threads = {threads}"
            );
            println!(
                "wall-s per simulated s {:.3}, particle-steps/s {:.3e}",
                r.wall_per_sim, r.particle_steps_per_s
            );
        }),
        Cmd::Bench {
            duration, scene, ..
        } => load_scene(&scene, Scene::t3_with_screens()).and_then(|s| {
            println!(
                "T3 benchmark: {} fluid particles, dt = {} s, resonant X0/L = 0.005",
                tld_solver::Solver::new(&s)
                    .map_err(|e| e.to_string())?
                    .n_fluid(),
                s.numerics.dt
            );
            println!(
                "{:>8} {:>22} {:>20}",
                "threads", "wall-s per simulated s", "particle-steps/s"
            );
            for threads in [1, 2] {
                let r = bench::with_threads(threads, || bench::measure(&s, duration, 0.005))?;
                println!(
                    "{threads:>8} {:>22.3} {:>20.3e}",
                    r.wall_per_sim, r.particle_steps_per_s
                );
            }
            Ok(())
        }),
        Cmd::Demo {
            duration,
            step,
            sigma,
            seed,
            preset,
            skip,
            out,
        } => demo::demo(&demo::DemoOptions {
            duration,
            comm_step: step,
            sigma,
            seed,
            preset,
            skip,
            out,
        }),
        Cmd::Cosim { scene, rebuild } => cosim_cmd::cosim(&scene, rebuild),
        Cmd::Sweep {
            scene,
            x0,
            beta,
            duration,
            lowpass,
            steady,
            histories,
            modes,
            out,
        } => load_scene(&scene, Scene::t3_with_screens()).and_then(|s| {
            let point = sweep::PointOptions {
                x0,
                duration,
                lowpass: (lowpass > 0.0).then_some(lowpass),
                steady,
                ..Default::default()
            };
            sweep::cmd_sweep(
                &s,
                sweep::SweepCmd {
                    betas: sweep::parse_betas(&beta)?,
                    point,
                    out,
                    histories,
                    modes,
                },
            )
        }),
        Cmd::Mech {
            scene,
            x0,
            beta,
            modes,
            out,
        } => load_scene(&scene, Scene::t3_with_screens())
            .and_then(|s| sweep::cmd_mech(&s, x0, &sweep::parse_betas(&beta)?, modes, &out)),
        Cmd::Compare { a, b } => sweep::cmd_compare(&a, &b),
        Cmd::Soak {
            duration,
            methods,
            sigma,
            seed,
            preset,
            sample,
            skip,
            jobs,
            out,
        } => soak::soak(&soak::SoakOptions {
            duration,
            methods,
            sigma,
            seed,
            preset,
            sample,
            skip,
            jobs,
            out,
            progress: true,
            command: soak::command_line(),
            checkpoint: soak::CHECKPOINT_WALL,
        })
        .map(|_| ()),
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

/// Logical cores available to this process.
fn num_cpus() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
