//! The containment soak behind `tld soak` (docs/model.md D15, docs/validation.md V10; thesis §4.2.3
//! and §4.4.2).
//!
//! The thesis's 'Random' SDOF structure (Table 3.1: Ms = 4480 kg, Cs = 31 N s/m, Ks = 55 100 N/m)
//! carries the T3 TLD with the FMU's default screens (0.4 L and 0.6 L, Cl = 2.16,
//! `Scene::t3_with_screens`) under band-limited white noise (0.2–1.2 Hz, σ_F = 300 N by default,
//! fixed seed) for a long record, once per D15 containment method:
//!
//! | method | `wall_velocity_q` | `reflection` | `buffer_zone` | `walls.layers` | thesis name |
//! |---|---|---|---|---|---|
//! | `bare` | 2.0 | no | no | 3 | base simulation (Adami walls) |
//! | `muta` | 1.0 | no | no | 3 | q_b = 1.0 |
//! | `reflection` | 2.0 | yes | no | 3 | conditional |
//! | `muta+reflection` | 1.0 | yes | no | 3 | recommendation; = `Containment::default()` |
//! | `buffer` | 2.0 | no | yes | 3 | buffer zone |
//! | `layers4` | 2.0 | no | no | 4 | n_bl = 4 |
//!
//! The solver is driven directly (no FMU) through [`SolverTld`] by the staggered
//! master [`tld_cosim::CoSimulation`] at communication step = SPH dt, exactly as the
//! accuracy–cost study ([`crate::study`]) does. `Solver::fluid_inside` is sampled every `sample` seconds. A method whose run fails (a
//! `StepError`, e.g. the time-step limit broken by a violent splash or a particle falling
//! outside the tank) is recorded with its failure time and message; the other methods still run.
//!
//! Outputs in `out`: `soak.csv` (`t [s]`, one `fluid_inside` column per method), `soak.svg`
//! (fluid_inside vs time) and `summary.md` (per-method table and the command line). They are
//! rewritten after every finished method and, in a sequential soak, every two wall minutes with
//! the running method's partial record, so a long soak can be inspected (or stopped) while it runs.

use crate::plot::{self, Panel, Series};
use crate::solver_tld::SolverTld;
use crate::table::Table;
use indicatif::{MultiProgress, ProgressBar};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;
use tld_cosim::{post, BandLimitedNoise, CoSimulation, Sdof};
use tld_solver::{Scene, Solver};

/// Structure record interval for the RMS displacement and wave height, s.
const RECORD_DT: f64 = 0.01;

/// A D15 containment method (thesis §4.2.3) as a change of the scene's `containment` and `walls`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Bare Adami walls (D11): wall-velocity support q_b = 2.0, no reflection, no buffer zone.
    Bare,
    /// Muta: wall-velocity support reduced to q_b = 1.0.
    Muta,
    /// Reflection of particles found outside the tank ("conditional" method), q_b = 2.0.
    Reflection,
    /// q_b = 1.0 plus reflection: the thesis's recommendation and the product default.
    MutaReflection,
    /// Buffer zone: fluid–wall pairs with the fluid moving away from the wall skipped, q_b = 2.0.
    Buffer,
    /// Four wall layers instead of three, q_b = 2.0 (thesis n_bl = 4).
    Layers4,
}

impl Method {
    /// Every method, in the order of the table above.
    pub const ALL: [Method; 6] = [
        Method::Bare,
        Method::Muta,
        Method::Reflection,
        Method::MutaReflection,
        Method::Buffer,
        Method::Layers4,
    ];

    /// The method called `name` ([`Method::name`]).
    pub fn from_name(name: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Command-line name (`--methods`).
    pub fn name(self) -> &'static str {
        match self {
            Method::Bare => "bare",
            Method::Muta => "muta",
            Method::Reflection => "reflection",
            Method::MutaReflection => "muta+reflection",
            Method::Buffer => "buffer",
            Method::Layers4 => "layers4",
        }
    }

    /// The containment settings in words, for the summary.
    pub fn describe(self) -> &'static str {
        match self {
            Method::Bare => "q_b = 2.0, no reflection, no buffer, 3 layers",
            Method::Muta => "q_b = 1.0, no reflection, no buffer, 3 layers",
            Method::Reflection => "q_b = 2.0, reflection, no buffer, 3 layers",
            Method::MutaReflection => "q_b = 1.0, reflection, no buffer, 3 layers",
            Method::Buffer => "q_b = 2.0, no reflection, buffer zone, 3 layers",
            Method::Layers4 => "q_b = 2.0, no reflection, no buffer, 4 layers",
        }
    }

    /// Whether the method reflects particles found outside the tank back inside.
    pub fn reflects(self) -> bool {
        matches!(self, Method::Reflection | Method::MutaReflection)
    }

    /// Set the scene's D15 fields (`containment.*`, `walls.layers`) for this method.
    pub fn apply(self, scene: &mut Scene) {
        let c = &mut scene.containment;
        c.wall_velocity_q = match self {
            Method::Muta | Method::MutaReflection => 1.0,
            _ => 2.0,
        };
        c.reflection = self.reflects();
        c.buffer_zone = self == Method::Buffer;
        scene.walls.layers = if self == Method::Layers4 { 4 } else { 3 };
    }
}

/// Options of `tld soak` (see `tld soak --help`).
#[derive(Clone, Debug)]
pub struct SoakOptions {
    /// Simulated seconds per method.
    pub duration: f64,
    /// Containment methods, run in this order.
    pub methods: Vec<Method>,
    /// Force RMS σ_F, N.
    pub sigma: f64,
    /// Seed of the noise phases.
    pub seed: u64,
    /// Accuracy preset (`draft`, `standard`, `fine`, `accurate`).
    pub preset: String,
    /// Sampling interval of `fluid_inside`, s.
    pub sample: f64,
    /// Seconds skipped by the RMS values (default 15 % of the record).
    pub skip: Option<f64>,
    /// Methods run at once (1 = sequential).
    pub jobs: usize,
    /// Output directory.
    pub out: PathBuf,
    /// Show progress bars and progress lines.
    pub progress: bool,
    /// The command line, written into the summary.
    pub command: String,
    /// Wall seconds between checkpoints of a running method ([`CHECKPOINT_WALL`]).
    pub checkpoint: f64,
}

impl SoakOptions {
    fn skip(&self) -> f64 {
        self.skip
            .unwrap_or(0.15 * self.duration)
            .min(0.9 * self.duration)
    }

    /// The scene of one method: T3 with the default screens, the preset, the method's D15 fields.
    pub fn scene(&self, m: Method) -> Scene {
        let mut s = Scene::t3_with_screens();
        s.numerics.preset = Some(self.preset.clone());
        m.apply(&mut s);
        s
    }
}

/// Result of one method's soak.
#[derive(Clone, Debug)]
pub struct MethodResult {
    /// The method.
    pub method: Method,
    /// Fluid particles at the start.
    pub n_fluid: usize,
    /// `(t [s], fluid_inside [1])` at t = 0 and every sample interval up to the end or the failure.
    pub samples: Vec<(f64, f64)>,
    /// Simulated time reached, s.
    pub t_end: f64,
    /// Particle reflections (D15) counted by the solver.
    pub reflections: u64,
    /// Times `Solver::advance` halved its internal step to respect the time-step limit.
    pub refinements: u64,
    /// RMS structure displacement X after the skip, m (NaN if the run ended before it).
    pub x_rms: f64,
    /// RMS wave height at 0.05 L after the skip, m.
    pub eta_rms: f64,
    /// Wall time of the coupled loop, s.
    pub wall: f64,
    /// `(t [s], message)` if the run stopped early.
    pub failure: Option<(f64, String)>,
    /// `false` for a checkpoint of a method still running.
    pub complete: bool,
}

impl MethodResult {
    /// Last sampled `fluid_inside`.
    pub fn final_inside(&self) -> f64 {
        self.samples.last().map_or(1.0, |s| s.1)
    }
    /// Fluid particles outside the tank at the last sample.
    pub fn lost(&self) -> usize {
        ((1.0 - self.final_inside()) * self.n_fluid as f64).round() as usize
    }
}

/// A priori wall-s per simulated s of one soak method on one core (low, high): the violent
/// record's step refinements make it 2–6 times a resonant run of the same preset. `draft` and
/// `accurate` as measured (docs/containment-soak.md: 1.2–2.7 and 8.0 with the other core busy),
/// `standard` and `fine` scaled from `draft` by the presets' cost (`draft` about 0.3 of
/// `standard`, `fine` about twice it).
pub fn wall_per_simulated_s(preset: &str) -> (f64, f64) {
    match preset {
        "draft" => (1.2, 2.7),
        "fine" => (8.0, 18.0),
        "accurate" => (5.0, 10.0),
        _ => (4.0, 9.0),
    }
}

/// Wall seconds between checkpoints of a running method (partial outputs and a progress line).
pub const CHECKPOINT_WALL: f64 = 120.0;

/// The result of `m` so far (`complete` = the run has ended, by reaching the duration or failing).
fn result_of(
    o: &SoakOptions,
    m: Method,
    sim: &CoSimulation<Sdof, SolverTld>,
    samples: &[(f64, f64)],
    wall: f64,
    failure: Option<(f64, String)>,
    complete: bool,
) -> MethodResult {
    let h = sim.history();
    let (fs, skip) = (h.fs(), o.skip());
    let past_skip = post::skip_index(fs, skip) < h.len();
    let rms = |v: Vec<f64>| {
        if past_skip {
            post::rms(&v, fs, skip)
        } else {
            f64::NAN
        }
    };
    MethodResult {
        method: m,
        n_fluid: sim.tld.0.n_fluid(),
        samples: samples.to_vec(),
        t_end: sim.time(),
        reflections: sim.tld.0.reflections(),
        refinements: sim.tld.0.refinements(),
        x_rms: rms(h.x()),
        eta_rms: rms(h.eta(0)),
        wall,
        failure,
        complete,
    }
}

/// Soak one method (never `Err` for a failed step: the failure is part of the result).
/// `checkpoint` receives the partial result every `o.checkpoint` wall seconds.
pub fn run_method(
    o: &SoakOptions,
    m: Method,
    pb: &ProgressBar,
    checkpoint: &mut dyn FnMut(&MethodResult),
) -> Result<MethodResult, String> {
    let solver = crate::start::solver(&o.scene(m), |l| {
        crate::progress::say(pb, format!("{}: {l}", m.name()))
    })
    .map_err(|e| format!("{}: {e}", m.name()))?;
    let dt = solver.dt();
    let every = (RECORD_DT / dt).round().max(1.0) as usize;
    let structure = Sdof::thesis_random().with_force(BandLimitedNoise::thesis(o.sigma, o.seed));
    let mut sim = CoSimulation::new(structure, SolverTld(solver), dt).with_record_every(every);
    let mut samples = vec![(0.0, sim.tld.0.fluid_inside())];
    let n = (o.duration / o.sample - 1e-9).ceil().max(1.0) as usize;
    let mut failure = None;
    let clock = Instant::now();
    let mut next_checkpoint = o.checkpoint;
    for k in 1..=n {
        let t = (k as f64 * o.sample).min(o.duration);
        if let Err(e) = sim.run_until(t, |_| {}) {
            failure = Some((sim.time(), e));
            break;
        }
        let inside = sim.tld.0.fluid_inside();
        samples.push((t, inside));
        pb.set_position((t * 1000.0).round() as u64);
        let wall = clock.elapsed().as_secs_f64();
        if wall >= next_checkpoint && k < n {
            next_checkpoint = wall + o.checkpoint;
            let r = result_of(o, m, &sim, &samples, wall, None, false);
            if o.progress {
                crate::progress::say(
                    pb,
                    format!(
                        "{}: t = {t:.0} s, fluid_inside = {inside:.5}, reflections = {}, step refinements = {}, wall {wall:.0} s ({:.2} wall-s per simulated s)",
                        m.name(),
                        r.reflections,
                        r.refinements,
                        wall / t
                    ),
                );
            }
            checkpoint(&r);
        }
    }
    let wall = clock.elapsed().as_secs_f64();
    if o.progress {
        match &failure {
            Some((t, e)) => {
                crate::progress::say(pb, format!("{}: FAILED at t = {t:.3} s: {e}", m.name()))
            }
            None => crate::progress::say(
                pb,
                format!(
                    "{}: done, fluid_inside = {:.5}, wall {wall:.0} s",
                    m.name(),
                    samples.last().map_or(1.0, |s| s.1)
                ),
            ),
        }
    }
    Ok(result_of(o, m, &sim, &samples, wall, failure, true))
}

/// Check the options and every method's scene (before the first long run).
pub fn validate(o: &SoakOptions) -> Result<(), String> {
    if !(o.duration > 0.0 && o.sample > 0.0 && o.sigma >= 0.0) {
        return Err("need --duration > 0, --sample > 0 and --sigma >= 0".into());
    }
    if o.methods.is_empty() {
        return Err("--methods: give at least one method".into());
    }
    for &m in &o.methods {
        Solver::new(&o.scene(m)).map_err(|e| format!("{}: {e}", m.name()))?;
    }
    Ok(())
}

/// Run the soak: every method of `o.methods` (in parallel when `o.jobs > 1`), writing the outputs
/// after each finished method and at the end; run sequentially, also every
/// `o.checkpoint` wall seconds with the running method's partial record (marked "running").
/// With `o.progress`, progress bars and a line per checkpoint and finished method.
pub fn soak(o: &SoakOptions) -> Result<Vec<MethodResult>, String> {
    validate(o)?;
    std::fs::create_dir_all(&o.out).map_err(|e| format!("{}: {e}", o.out.display()))?;
    let mp = MultiProgress::new();
    if !o.progress {
        mp.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let bar = |m: Method| {
        mp.add(crate::progress::bar(
            o.duration,
            &format!("soak {}", m.name()),
        ))
    };
    let mut done: Vec<MethodResult> = Vec::new();
    if o.jobs <= 1 {
        for &m in &o.methods {
            let pb = bar(m);
            let mut io_error = None;
            let r = run_method(o, m, &pb, &mut |partial| {
                let mut all = done.clone();
                all.push(partial.clone());
                if let Err(e) = write_outputs(o, &all) {
                    io_error.get_or_insert(e);
                }
            })?;
            pb.finish_and_clear();
            if let Some(e) = io_error {
                return Err(e);
            }
            done.push(r);
            write_outputs(o, &done)?;
        }
    } else {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(o.jobs)
            .build()
            .map_err(|e| e.to_string())?;
        let bars: Vec<ProgressBar> = o.methods.iter().map(|&m| bar(m)).collect();
        done = pool.install(|| {
            o.methods
                .par_iter()
                .zip(&bars)
                .map(|(&m, pb)| {
                    let r = run_method(o, m, pb, &mut |_| {});
                    pb.finish_and_clear();
                    r
                })
                .collect::<Result<Vec<_>, String>>()
        })?;
        write_outputs(o, &done)?;
    }
    Ok(done)
}

fn fmt_or_dash(v: f64, f: impl Fn(f64) -> String) -> String {
    if v.is_finite() {
        f(v)
    } else {
        "–".into()
    }
}

/// The per-method markdown table of the summary.
pub fn table_md(results: &[MethodResult]) -> String {
    let mut s = String::from(
        "| method | containment (D15) | simulated [s] | final fluid_inside | particles lost | lost [%] | reflections | step refinements | RMS X [m] | RMS eta_left [m] | wall [s] | wall-s per simulated s |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in results {
        let refl = if r.method.reflects() {
            r.reflections.to_string()
        } else {
            "–".into()
        };
        let _ = writeln!(
            s,
            "| {} | {} | {:.1}{} | {:.5} | {} of {} | {:.2} | {} | {} | {} | {} | {:.0} | {:.3} |",
            r.method.name(),
            r.method.describe(),
            r.t_end,
            match (&r.failure, r.complete) {
                (Some(_), _) => " (failed)",
                (None, false) => " (running)",
                _ => "",
            },
            r.final_inside(),
            r.lost(),
            r.n_fluid,
            100.0 * (1.0 - r.final_inside()),
            refl,
            r.refinements,
            fmt_or_dash(r.x_rms, |v| format!("{v:.4e}")),
            fmt_or_dash(r.eta_rms, |v| format!("{v:.4e}")),
            r.wall,
            r.wall / r.t_end.max(1e-12)
        );
    }
    s
}

/// Write `soak.csv`, `soak.svg` and `summary.md` for the methods finished so far.
pub fn write_outputs(o: &SoakOptions, results: &[MethodResult]) -> Result<(), String> {
    let mut header = vec!["t [s]".to_string()];
    header.extend(
        results
            .iter()
            .map(|r| format!("fluid_inside {} [1]", r.method.name())),
    );
    let rows = results.iter().map(|r| r.samples.len()).max().unwrap_or(0);
    let mut table = Table {
        header,
        rows: Vec::with_capacity(rows),
    };
    for i in 0..rows {
        let t = results
            .iter()
            .find_map(|r| r.samples.get(i).map(|s| s.0))
            .unwrap_or(f64::NAN);
        let mut row = vec![t];
        row.extend(
            results
                .iter()
                .map(|r| r.samples.get(i).map_or(f64::NAN, |s| s.1)),
        );
        table.push(row);
    }
    table.write(&o.out.join("soak.csv"))?;
    let title = format!(
        "Containment soak (D15): SDOF 'Random' + T3 TLD, σ_F = {} N, preset {}",
        o.sigma, o.preset
    );
    let names: Vec<String> = results
        .iter()
        .map(|r| r.method.name().to_string())
        .collect();
    plot::write(
        &o.out.join("soak.svg"),
        &[Panel {
            title: &title,
            x_label: "t [min]",
            y_label: "fluid_inside [1]",
            log_y: false,
            series: results
                .iter()
                .zip(&names)
                .map(|(r, n)| Series {
                    label: n,
                    points: r.samples.iter().map(|s| (s.0 / 60.0, s.1)).collect(),
                    markers: false,
                })
                .collect(),
        }],
    )?;
    std::fs::write(o.out.join("summary.md"), summary_md(o, results))
        .map_err(|e| format!("{}: {e}", o.out.join("summary.md").display()))
}

fn summary_md(o: &SoakOptions, results: &[MethodResult]) -> String {
    let sc = o
        .scene(Method::MutaReflection)
        .resolved()
        .unwrap_or_default();
    let n = &sc.numerics;
    let mut s = String::from("# Containment soak (D15)\n\n");
    let _ = writeln!(s, "Command: `{}`\n", o.command);
    let _ = writeln!(
        s,
        "SDOF 'Random' structure (Ms = 4480 kg, Cs = 31 N s/m, Ks = 55 100 N/m) + T3 TLD (L = b = {} m, h = {} m, screens at 0.4 L and 0.6 L, Cl = 2.16), \
         preset `{}` (dp = {} mm, dt = {} ms, h/dp = {}, {} fluid particles), communication step = dt, \
         band-limited white-noise force 0.2–1.2 Hz, σ_F = {} N, seed {}; {} s simulated per method; \
         fluid_inside sampled every {} s; RMS values after t = {:.0} s; {} rayon thread(s), {} method(s) at once.\n",
        sc.tank.length,
        sc.tank.depth,
        o.preset,
        1e3 * n.dp,
        1e3 * n.dt,
        n.h_dp,
        results.first().map_or(0, |r| r.n_fluid),
        o.sigma,
        o.seed,
        o.duration,
        o.sample,
        o.skip(),
        rayon::current_num_threads(),
        o.jobs.max(1)
    );
    s += &table_md(results);
    s += "\nParticles lost = fluid particles outside the tank box (0 ≤ x ≤ L, z ≥ 0; open top) at the last sample; \
          reflections are counted only by the methods that reflect. Files: `soak.csv` (t [s], fluid_inside per method [1]), `soak.svg`.\n";
    let failed: Vec<&MethodResult> = results.iter().filter(|r| r.failure.is_some()).collect();
    if !failed.is_empty() {
        s += "\n## Failed runs\n\n";
        for r in failed {
            let (t, e) = r.failure.as_ref().expect("failed");
            let _ = writeln!(s, "- `{}` stopped at t = {t:.3} s: {e}", r.method.name());
        }
    }
    s
}

#[cfg(test)]
mod tests;
