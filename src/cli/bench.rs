//! `tld bench`.

use clap::Args;
use std::path::PathBuf;
use tld::bench;
use tld::peer::{self, Peer, Plan, Tank};
use tld_solver::{Scene, Solver};

#[derive(Args)]
pub struct BenchArgs {
    /// Simulated seconds timed per case.
    #[arg(long, default_value_t = 5.0)]
    duration: f64,
    /// Scene file (default: T3 with screens at 0.4 L and 0.6 L, the FMU default).
    scene: Option<PathBuf>,
    /// Instead: the cost of each effect on/off (docs/performance.md): wall-s per simulated s of
    /// each case's median and mean step and its mean against the clean tank's, at each of
    /// --threads, the cases stepped in turn in blocks of 50 steps in one process.
    #[arg(long)]
    effects: bool,
    /// Instead: through the packaged FMU at its defaults (rebuilt if stale), one fmi2DoStep per
    /// SPH step; threads = RAYON_NUM_THREADS or all cores.
    #[arg(long, conflicts_with_all = ["effects", "scene"])]
    fmu: bool,
    /// With --fmu: use the packaged FMU as it is (target/fmu/TunedLiquidDamper.fmu), packaging
    /// it only when missing.
    #[arg(long, requires = "fmu")]
    no_rebuild: bool,
    /// Thread counts of the direct benchmark (and of --peer and --effects), comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [1, 2])]
    threads: Vec<usize>,
    /// Print one JSON line per case (wall_per_sim, median_step_wall_per_sim,
    /// particle_steps_per_s, fluid, threads, path, one_thread_share, start_s).
    #[arg(long, conflicts_with = "effects")]
    json: bool,
    /// Instead: the project (through the FMU and directly) beside a registry peer on the same
    /// tank, dp, dt and simulated time, alternating, with the ratio of every pair. Known peer:
    /// splishsplash (SPlisHSPlasH 2.19 DFSPH from PyPI, installed into --peer-venv on first use).
    #[arg(long, conflicts_with_all = ["effects", "scene", "fmu", "json"])]
    peer: Option<Peer>,
    /// With --peer: rounds per thread count (each round: FMU, peer and direct, the order turning
    /// by one each round; 3 rounds put each code once in each place).
    #[arg(long, default_value_t = 3, requires = "peer")]
    rounds: usize,
    /// With --peer: the Python environment that has (or gets) the peer; default
    /// target/bench-venv (created with `python3 -m venv`, or $PYTHON).
    #[arg(long, requires = "peer")]
    peer_venv: Option<PathBuf>,
    /// With --peer: print the commands of one round and exit (nothing is installed or run).
    #[arg(long, requires = "peer")]
    dry_run: bool,
}

/// One JSON line of `--json`.
fn json_line(path: &str, threads: &str, fluid: usize, r: &bench::BenchResult) -> String {
    serde_json::json!({
        "path": path,
        "threads": threads,
        "fluid": fluid,
        "wall_per_sim": r.wall_per_sim,
        "median_step_wall_per_sim": r.median_step_wall_per_sim,
        "particle_steps_per_s": r.particle_steps_per_s,
        "one_thread_share": r.one_thread_share,
        "start_s": r.start_s,
    })
    .to_string()
}

pub fn main(a: BenchArgs) -> Result<(), String> {
    if let Some(p) = a.peer {
        return side_by_side(&a, p);
    }
    if a.threads.is_empty() || a.threads.contains(&0) {
        return Err("--threads: give thread counts >= 1, e.g. --threads 1,2".into());
    }
    if a.effects {
        let cases = bench::effect_cases();
        for &threads in &a.threads {
            let costs = bench::measure_effects(&cases, a.duration, threads)?;
            println!(
                "T3 effects at resonance X0/L = 0.005, {threads} thread(s), {} simulated s of each case, the cases in turn in blocks of {} steps",
                a.duration,
                bench::EFFECT_BLOCK
            );
            println!(
                "{:<80} {:>18} {:>16} {:>18}",
                "case", "wall-s/s, median", "wall-s/s, mean", "mean / first's"
            );
            for (case, c) in cases.iter().zip(&costs) {
                println!(
                    "{:<80} {:>18.3} {:>16.3} {:>17.3}x",
                    case.name,
                    c.median,
                    c.mean,
                    c.mean / costs[0].mean
                );
            }
        }
        return Ok(());
    }
    if a.fmu {
        let (r, n) = bench::measure_fmu(a.duration, 0.005, !a.no_rebuild)?;
        let threads = std::env::var("RAYON_NUM_THREADS").unwrap_or_else(|_| {
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            format!("all cores ({cores})")
        });
        for note in &r.thread_notes {
            eprintln!("{note}");
        }
        if a.json {
            println!("{}", json_line("fmu", &threads, n, &r));
            return Ok(());
        }
        println!(
            "T3 through the FMU: {n} fluid particles, dt = 5e-4 s, one doStep per SPH step, resonant X0/L = 0.005, threads = {threads}"
        );
        println!(
            "wall-s per simulated s {:.3} (median doStep {:.3}), particle-steps/s {:.3e}; start (load, instantiate, equilibrium start) {:.2} wall-s, not timed above",
            r.wall_per_sim, r.median_step_wall_per_sim, r.particle_steps_per_s, r.start_s
        );
        return Ok(());
    }
    let s = super::load_scene(&a.scene, Scene::t3_with_screens())?;
    let started = std::time::Instant::now();
    let n = Solver::new(&s).map_err(|e| e.to_string())?.n_fluid();
    let start_s = started.elapsed().as_secs_f64();
    if !a.json {
        println!(
            "T3 benchmark: {n} fluid particles, dt = {} s, resonant X0/L = 0.005",
            s.numerics.dt
        );
        println!(
            "start (Solver::new with the scene's equilibrium start, once per process and scene; not in the figures below): {start_s:.2} wall-s"
        );
        println!(
            "{:>8} {:>22} {:>14} {:>20} {:>26}",
            "threads",
            "wall-s per simulated s",
            "median step",
            "particle-steps/s",
            "steps on 1 thread (auto)"
        );
    }
    for &threads in &a.threads {
        let mut r = bench::with_threads(threads, || bench::measure(&s, a.duration, 0.005))?;
        // The settling is paid by the first Solver::new of the process (above); report that.
        r.start_s = start_s;
        if a.json {
            println!("{}", json_line("solver", &threads.to_string(), n, &r));
        } else {
            println!(
                "{threads:>8} {:>22.3} {:>14.3} {:>20.3e} {:>25.0}%",
                r.wall_per_sim,
                r.median_step_wall_per_sim,
                r.particle_steps_per_s,
                100.0 * r.one_thread_share.unwrap_or(f64::NAN)
            );
        }
    }
    Ok(())
}

/// `--peer`: the project and the peer alternating, a table of every round and the medians.
fn side_by_side(a: &BenchArgs, p: Peer) -> Result<(), String> {
    if a.threads.is_empty() || a.threads.contains(&0) || a.rounds == 0 {
        return Err("--peer: give --threads >= 1 and --rounds >= 1".into());
    }
    if !(a.duration.is_finite() && a.duration > 0.0) {
        return Err(format!("--duration: must be > 0 s, got {}", a.duration));
    }
    let venv = a.peer_venv.clone().unwrap_or_else(peer::default_venv);
    let tld = std::env::current_exe().map_err(|e| format!("the tld executable: {e}"))?;
    let scene = Scene::t3_with_screens();
    let mut plan = Plan {
        peer: p,
        threads: a.threads.clone(),
        rounds: a.rounds,
        duration: a.duration,
        python: venv.join("bin").join("python"),
        tld,
        tank: Tank::of(&scene, 0.005),
    };
    if a.dry_run {
        let script = venv.join("splishsplash_tank.py");
        for side in [peer::Side::Fmu, peer::Side::Peer, peer::Side::Direct] {
            for &t in &plan.threads {
                println!("{}", peer::show(&peer::command(&plan, side, t, &script)));
            }
        }
        return Ok(());
    }
    plan.python = peer::ensure_peer_python(&venv, p)?;
    tld::fmu_host::ensure_fmu(true)?;
    let n = bench::fluid_particles(&scene)?;
    println!(
        "T3 ({n} fluid particles, dp = {} m, dt = {} s, resonant X0/L = 0.005, {} simulated s \
         timed after 0.2 s): the project (FMU default: 2 screens) beside {} (no screens), \
         the order of the runs turning by one each round (F FMU, P peer, D direct)",
        plan.tank.dp,
        plan.tank.dt,
        plan.duration,
        peer::SPLISHSPLASH_PACKAGE
    );
    println!(
        "{:>7} {:>5} {:>5} | {:>27} | {:>27} | {:>27} | {:>8} {:>11}",
        "threads",
        "load",
        "order",
        "FMU wall-s/s, p-steps/s",
        "peer wall-s/s, p-steps/s",
        "direct wall-s/s, p-steps/s",
        "peer/FMU",
        "peer/direct"
    );
    let cell =
        |t: &peer::Timing| format!("{:>8.3} {:>18.3e}", t.wall_per_sim, t.particle_steps_per_s);
    let rounds = peer::run(&plan, |r| {
        let (rf, rd) = r.ratios();
        println!(
            "{:>7} {:>5} {:>5} | {:>27} | {:>27} | {:>27} | {:>7.2}x {:>10.2}x",
            r.threads,
            r.load.map_or("-".into(), |l| format!("{l:.1}")),
            r.order_letters(),
            cell(&r.fmu),
            cell(&r.peer),
            cell(&r.direct),
            rf,
            rd
        );
    })?;
    for &t in &plan.threads {
        let of: Vec<&peer::Round> = rounds.iter().filter(|r| r.threads == t).collect();
        let med = |f: &dyn Fn(&peer::Round) -> f64| peer::median(of.iter().map(|r| f(r)).collect());
        println!(
            "median, {t} thread(s): FMU {:.3}, peer {:.3}, direct {:.3} wall-s per simulated s; \
             the project is {:.2}x (FMU) and {:.2}x (direct) as fast as the peer",
            med(&|r| r.fmu.wall_per_sim),
            med(&|r| r.peer.wall_per_sim),
            med(&|r| r.direct.wall_per_sim),
            med(&|r| r.ratios().0),
            med(&|r| r.ratios().1)
        );
        let (f, p, d) = peer::fastest(of.iter().copied());
        println!(
            "fastest, {t} thread(s): FMU {f:.3}, peer {p:.3}, direct {d:.3} wall-s per simulated \
             s; the project is {:.2}x (FMU) and {:.2}x (direct) as fast as the peer",
            p / f,
            p / d
        );
    }
    Ok(())
}
