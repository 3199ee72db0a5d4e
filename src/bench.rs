//! Benchmarks behind `tld bench`: wall time per simulated second and particle-steps per second
//! (docs/performance.md), on T3 defaults under resonant sine base motion X0/L = 0.005, directly,
//! per effect and through the packaged FMU. Timing lives here, never in tests.

use crate::fmu_host::{ensure_fmu, FmuTld};
use crate::mechanical::omega1;
use std::time::Instant;
use tld_cosim::excitation::{Harmonic, Signal};
use tld_cosim::TldModel;
use tld_solver::{BaseAccel, Scene, Solver, ThreadPolicy};

/// Result of one benchmark case.
pub struct BenchResult {
    /// Wall seconds per simulated second: the whole timed run (every step, the candidate
    /// rebuilds and the steps that stalled on a descheduled thread among them).
    pub wall_per_sim: f64,
    /// Wall seconds per simulated second of the median step: leaves out the candidate rebuilds
    /// and the steps that stalled on a descheduled thread, not a core another tenant holds
    /// through the run (docs/performance.md#t3-at-defaults).
    pub median_step_wall_per_sim: f64,
    /// Fluid particle-steps per wall second.
    pub particle_steps_per_s: f64,
    /// Share of the timed steps that ran on one thread (the solver's automatic thread choice,
    /// `tld_solver::ThreadPolicy`); `None` through the FMU, which logs its choice instead.
    pub one_thread_share: Option<f64>,
    /// The FMU's log lines about its thread choice during the run.
    pub thread_notes: Vec<String>,
    /// Wall seconds of the start, before the timed steps and not in `wall_per_sim`: building the
    /// solver (`Solver::new`, including the equilibrium start's settling, cached per process and
    /// scene) or, through the FMU, unpacking, loading and initialising the instance.
    pub start_s: f64,
}

/// The wall time of each timed step (s).
#[derive(Default)]
struct StepTimes(Vec<f64>);

impl StepTimes {
    /// Run `step`, keeping its wall time.
    fn time<T>(&mut self, step: impl FnOnce() -> T) -> T {
        let t0 = Instant::now();
        let out = step();
        self.0.push(t0.elapsed().as_secs_f64());
        out
    }

    /// The median step and the mean step, each over `dt` (wall-s per simulated s).
    fn per_simulated_second(&mut self, dt: f64) -> StepCost {
        let mean = self.0.iter().sum::<f64>() / self.0.len().max(1) as f64;
        self.0.sort_by(f64::total_cmp);
        let median = self.0.get(self.0.len() / 2).copied().unwrap_or(f64::NAN);
        StepCost {
            median: median / dt,
            mean: mean / dt,
        }
    }
}

/// Time `duration` simulated seconds of `scene` at resonance (X0/L = `x0_l`) after a 0.2 s warm-up.
pub fn measure(scene: &Scene, duration: f64, x0_l: f64) -> Result<BenchResult, String> {
    let started = Instant::now();
    let mut s = Solver::new(scene).map_err(|e| e.to_string())?;
    let start_s = started.elapsed().as_secs_f64();
    let ax = Harmonic::base_displacement(x0_l * scene.tank.length, omega1(scene));
    let accel = |time: f64| BaseAccel {
        ax: ax.value(time),
        az: 0.0,
    };
    let dt = s.dt();
    while s.time() < 0.2 {
        let a = accel(s.time());
        s.step(dt, a).map_err(|e| e.to_string())?;
    }
    let (t0, n0) = (Instant::now(), s.steps());
    let tsim0 = s.time();
    let mut one_thread = 0u64;
    let mut times = StepTimes::default();
    while s.time() < tsim0 + duration {
        let a = accel(s.time());
        times.time(|| s.step(dt, a)).map_err(|e| e.to_string())?;
        one_thread += (s.step_threads() == 1) as u64;
    }
    let wall = t0.elapsed().as_secs_f64();
    let steps = (s.steps() - n0) as f64;
    Ok(BenchResult {
        wall_per_sim: wall / (s.time() - tsim0),
        median_step_wall_per_sim: times.per_simulated_second(dt).median,
        particle_steps_per_s: steps * s.n_fluid() as f64 / wall,
        one_thread_share: Some(one_thread as f64 / steps),
        thread_notes: Vec::new(),
        start_s,
    })
}

/// As [`measure`], through the packaged FMU (`target/fmu/TunedLiquidDamper.fmu`, rebuilt when
/// stale, or only when missing unless `rebuild`) at its defaults (T3 with screens, dt = 5e-4 s): one fmi2DoStep per SPH step with `ax`
/// set before it and every output (`Fx`, `Fz`, the three `eta`) read after it, as the
/// co-simulation master does. The FMU runs on
/// its own rayon pool, sized by `RAYON_NUM_THREADS` (default: all cores). Returns the result
/// and the fluid particle count.
pub fn measure_fmu(
    duration: f64,
    x0_l: f64,
    rebuild: bool,
) -> Result<(BenchResult, usize), String> {
    let fmu = ensure_fmu(rebuild)?;
    let started = Instant::now();
    let mut tld = FmuTld::load(&fmu, "bench", &[], true)?;
    let start_s = started.elapsed().as_secs_f64();
    let t = Scene::t3_with_screens();
    let n_fluid = fluid_particles(&t)?;
    let base = Harmonic::base_displacement(x0_l * t.tank.length, omega1(&t));
    let dt = t.numerics.dt;
    let accel = |time: f64| base.value(time);
    let warm = (0.2 / dt).round() as usize;
    let n = (duration / dt).round() as usize;
    let mut sink = 0.0;
    for k in 0..warm {
        sink += tld.step(dt, accel(k as f64 * dt), 0.0)?.fx;
    }
    let t0 = Instant::now();
    let mut times = StepTimes::default();
    for k in warm..warm + n {
        sink += times.time(|| tld.step(dt, accel(k as f64 * dt), 0.0))?.fx;
    }
    let wall = t0.elapsed().as_secs_f64();
    std::hint::black_box(sink);
    Ok((
        BenchResult {
            wall_per_sim: wall / (n as f64 * dt),
            median_step_wall_per_sim: times.per_simulated_second(dt).median,
            particle_steps_per_s: (n * n_fluid) as f64 / wall,
            one_thread_share: None,
            thread_notes: tld
                .take_log()
                .into_iter()
                .filter(|l| l.contains("threads:"))
                .collect(),
            start_s,
        },
        n_fluid,
    ))
}

/// Fluid particles of `scene`, counted from its lattice start (`initial.settle = 0`): the
/// equilibrium start moves the same particles, so the count needs no settling run.
pub fn fluid_particles(scene: &Scene) -> Result<usize, String> {
    let mut lattice = scene.clone();
    lattice.initial.settle = Some(0.0);
    Ok(Solver::new(&lattice).map_err(|e| e.to_string())?.n_fluid())
}

/// Run `f` inside a rayon pool of `threads` threads.
pub fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
        .install(f)
}

/// One case of the effect benchmark: a scene, a vertical excitation amplitude and whether the
/// probes are read every step.
pub struct EffectCase {
    /// What the case switches, for the table.
    pub name: &'static str,
    /// The scene.
    pub scene: Scene,
    /// Vertical acceleration amplitude of `az sin(2 w1 t)`, m/s².
    pub az: f64,
    /// Read the wave heights after every step.
    pub read_probes: bool,
}

/// Steps of one case in a row in the effect benchmark before the next case takes its turn.
pub const EFFECT_BLOCK: usize = 50;

/// Wall-s per simulated s of the median and of the mean step of a run (the mean counts the
/// candidate rebuilds and the steps that stalled): what the effect benchmark measured for one
/// case.
#[derive(Clone, Copy, Debug)]
pub struct StepCost {
    /// Median step over dt.
    pub median: f64,
    /// Mean step over dt.
    pub mean: f64,
}

/// One case of the effect benchmark while it runs: its solver, its base motion and its step
/// times (s).
struct EffectRun<'a> {
    case: &'a EffectCase,
    solver: Solver,
    ax: Harmonic,
    az: Harmonic,
    times: StepTimes,
    sink: f64,
}

impl EffectRun<'_> {
    /// `steps` steps at resonance, each timed (with the probes read after it if the case asks).
    fn steps(&mut self, steps: usize) -> Result<(), String> {
        let dt = self.solver.dt();
        for _ in 0..steps {
            let time = self.solver.time();
            let a = BaseAccel {
                ax: self.ax.value(time),
                az: self.az.value(time),
            };
            let (solver, read) = (&mut self.solver, self.case.read_probes);
            self.sink += self.times.time(|| {
                solver.step(dt, a).map_err(|e| e.to_string())?;
                Ok::<f64, String>(if read {
                    solver.probe_elevations().iter().sum::<f64>()
                } else {
                    0.0
                })
            })?;
        }
        Ok(())
    }
}

/// The cost of every case at resonance X0/L = 0.005 on `threads` threads (`ThreadPolicy::All`):
/// `duration` simulated seconds of each after a 0.2 s warm-up, the cases stepped in turn in
/// blocks of [`EFFECT_BLOCK`] steps in one process, so that the machine's drifting speed falls
/// on all of them alike and their ratios mean something where single runs spread by ±20 %.
pub fn measure_effects(
    cases: &[EffectCase],
    duration: f64,
    threads: usize,
) -> Result<Vec<StepCost>, String> {
    with_threads(threads, || {
        let mut runs = Vec::with_capacity(cases.len());
        for case in cases {
            let mut solver = Solver::new(&case.scene).map_err(|e| e.to_string())?;
            solver.set_thread_policy(ThreadPolicy::All);
            let w1 = omega1(&case.scene);
            let mut run = EffectRun {
                case,
                ax: Harmonic::base_displacement(0.005 * case.scene.tank.length, w1),
                az: Harmonic {
                    amplitude: case.az,
                    omega: 2.0 * w1,
                    phase: 0.0,
                },
                times: StepTimes::default(),
                sink: 0.0,
                solver,
            };
            let warm = (0.2 / run.solver.dt()).ceil() as usize;
            run.steps(warm)?;
            run.times = StepTimes::default();
            runs.push(run);
        }
        let dt_max = runs.iter().map(|r| r.solver.dt()).fold(0.0, f64::max);
        let blocks = ((duration / dt_max).ceil() as usize).div_ceil(EFFECT_BLOCK);
        for _ in 0..blocks {
            for run in &mut runs {
                run.steps(EFFECT_BLOCK)?;
            }
        }
        Ok(runs
            .iter_mut()
            .map(|r| {
                std::hint::black_box(r.sink);
                r.times.per_simulated_second(r.solver.dt())
            })
            .collect())
    })
}

/// The cases of the effect benchmark (docs/performance.md): T3 with each effect on and off. An
/// absent effect must cost nothing; a present-but-zero screen (Cl = 0) is shown too.
pub fn effect_cases() -> Vec<EffectCase> {
    let base = Scene::default();
    let with_screens = Scene::t3_with_screens();
    let mut zero_screens = with_screens.clone();
    zero_screens.screens.iter_mut().for_each(|s| s.cl = 0.0);
    let mut lid = base.clone();
    lid.tank.ceiling = true;
    lid.tank.height = 1.2 * lid.tank.depth;
    let mut inviscid = base.clone();
    inviscid.liquid.nu = 0.0;
    let mut no_reflection = base.clone();
    no_reflection.containment.reflection = false;
    let mut full_support = base.clone();
    full_support.containment.wall_velocity_q = 2.0;
    let mut buffer = base.clone();
    buffer.containment.buffer_zone = true;
    let mut no_probes = base.clone();
    no_probes.probes.x.clear();
    let case = |name, scene, az, read_probes| EffectCase {
        name,
        scene,
        az,
        read_probes,
    };
    vec![
        case(
            "clean tank (no screens, open top, nu = 1e-6, reflection, q_b = 1, probes not read)",
            base.clone(),
            0.0,
            false,
        ),
        case("+ 2 screens (Cl = 2.16)", with_screens, 0.0, false),
        case(
            "+ 2 screens with Cl = 0 (present, zero)",
            zero_screens,
            0.0,
            false,
        ),
        case("+ lid (G/h = 0.2)", lid, 0.0, false),
        case(
            "+ vertical excitation az = 0.1 g sin(2 w1 t)",
            base.clone(),
            0.981,
            false,
        ),
        case("nu = 0 (viscous sum off)", inviscid, 0.0, false),
        case("+ 3 probes read every step", base.clone(), 0.0, true),
        case("no probes at all", no_probes, 0.0, false),
        case("reflection off", no_reflection, 0.0, false),
        case("wall-velocity support q_b = 2", full_support, 0.0, false),
        case("+ buffer zone", buffer, 0.0, false),
    ]
}
