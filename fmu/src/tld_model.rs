//! The tuned-liquid-damper model behind the FMI shell (docs/fmu.md): the parameters become a
//! [`Scene`], fmi2ExitInitializationMode builds the [`Solver`] at rest, fmi2DoStep advances it
//! on its own grid of internal steps, and the outputs are read from it lazily.

use crate::model_description::DEFAULT_STEP_SIZE;
use crate::shell::logging::Logger;
use crate::shell::resources::Resources;
use crate::shell::scalar::{BooleanVr, Causality, RealVr, Start, StringVr, TypedVr, Var};
use crate::shell::state_format::Payload;
use crate::shell::values::Values;
use crate::shell::{Model, StepFailure};
use crate::vars::{self, SceneLink, AX, AZ, DT, ETA, FLUID_INSIDE, FX, FZ, SCENE, VARIABLES};
use tld_solver::start::{with_start, Note, Place};
use tld_solver::{num, BaseAccel, Scene, Screen, Solver, SolverState, StepError};

/// Bound on the work of one fmi2DoStep, in fluid-particle internal steps (particles x steps,
/// before refinements at the time-step limit): a doStep needing more is refused with fmi2Error
/// before any work, so a tiny dt or a huge communication step cannot hang the host. 1e9 is a
/// few minutes of wall time (about 6e6 particle-steps per second on 2 cores, docs/fmu.md).
pub const MAX_PARTICLE_STEPS_PER_DO_STEP: u64 = 1_000_000_000;

/// Internal steps one doStep may take for `n_fluid` particles ([`MAX_PARTICLE_STEPS_PER_DO_STEP`]).
pub fn max_steps_per_do_step(n_fluid: usize) -> u64 {
    (MAX_PARTICLE_STEPS_PER_DO_STEP / n_fluid.max(1) as u64).max(1)
}

/// Output groups that are evaluated together, in the order of [`TldModel::outputs_dirty`].
const FORCES: usize = 0;
const PROBES: usize = 1;
const CONTAINMENT: usize = 2;

/// The model of one instance, built from its parameters.
pub struct TldModel {
    scene: Scene,
    solver: Solver,
    /// Hash of the resolved scene: the fingerprint of saved states.
    scene_hash: u64,
    /// Output groups (forces, probes, containment) not yet evaluated since the last state change.
    outputs_dirty: [bool; 3],
    /// The host read the wave heights since the last doStep: the next doStep evaluates them at
    /// its end (D14), so that the read finds them ready (a host that never reads them pays
    /// nothing).
    probes_read: bool,
    /// The wave heights of the last evaluation (kept, so that a doStep allocates nothing).
    eta: Vec<f64>,
}

impl Payload for SolverState {
    fn encoded_len(&self) -> usize {
        SolverState::encoded_len(self)
    }
    fn write_to(&self, out: &mut [u8]) {
        SolverState::write_to(self, out)
    }
    fn from_bytes(b: &[u8]) -> Result<Self, String> {
        SolverState::from_bytes(b).map_err(|e| format!("the solver state: {e}"))
    }
    /// [`SolverState::check`]: sizes, finite values, positions inside the simulated domain.
    fn check(&self) -> Result<(), String> {
        SolverState::check(self).map_err(|e| format!("the solver state: {e}"))
    }
}

impl TldModel {
    /// Store the wave heights of the last evaluation (probes 1–3, D14; 0 beyond the scene's
    /// probes).
    fn set_eta(&mut self, values: &mut Values) {
        for (k, vr) in ETA.into_iter().enumerate() {
            values.put_real(vr, self.eta.get(k).copied().unwrap_or(0.0));
        }
        self.outputs_dirty[PROBES] = false;
    }
}

impl Model for TldModel {
    type Link = SceneLink;
    type State = SolverState;

    fn variables() -> &'static [Var<SceneLink>] {
        &VARIABLES
    }

    /// Resolve the parameters into a scene ([`scene_of`]), validate it (every problem at once,
    /// each naming the variable), build the solver at rest.
    fn build(values: &Values, log: &Logger, resources: &Resources) -> Result<Self, String> {
        let scene = scene_of(values, log, resources)?;
        let mut note = |n: Note| match n {
            Note::Event(l) => log.event(&l),
            Note::Warning(l) => log.warning(&l),
        };
        let solver = with_start(&scene, stored_place(resources), &mut note, || {
            crate::pool::run(|| Solver::new(&scene))
        })
        .map_err(|e| invalid(problem_lines(&e.0)))?;
        if let Some(note) = scene.added_mass_without_area() {
            log.warning(&note);
        }
        if let Some(note) = outputs_without_probes(scene.probes.x.len()) {
            log.warning(&note);
        }
        Ok(TldModel {
            scene_hash: crate::checksum::fnv1a(scene.to_toml().as_bytes()),
            scene,
            solver,
            outputs_dirty: [true; 3],
            probes_read: false,
            eta: Vec::new(),
        })
    }

    fn time_step(&self) -> f64 {
        self.solver.dt()
    }

    fn report(&self, time: f64, log: &Logger) {
        let s = &self.solver;
        log.event(&format!(
            "initialized: {} fluid, {} wall, {} screen particles; dp = {} m, dt = {} s; t = {}",
            s.n_fluid(),
            s.n_wall(),
            s.n_screen(),
            num(self.scene.numerics.dp),
            num(s.dt()),
            num(time)
        ));
        let (n, dt) = (s.n_fluid(), s.dt());
        let bound = max_steps_per_do_step(n);
        let cost = format!(
            "cost scale: {n} fluid particles, dt = {} s: {:.4e} internal steps ({:.3e} particle-steps) per simulated second; one doStep may take at most {bound} internal steps, i.e. communicationStepSize <= {:.4e} s",
            num(dt),
            1.0 / dt,
            n as f64 / dt,
            bound as f64 * dt
        );
        if (bound as f64) * dt < DEFAULT_STEP_SIZE {
            log.warning(&format!("{cost}: shorter than the default experiment's stepSize {DEFAULT_STEP_SIZE} s (is dt = {} s intended?)", num(dt)));
        } else {
            log.event(&cost);
        }
    }

    /// The Real and Boolean parameters report the effective values (scene file, preset
    /// applied).
    fn effective_parameters(&self, values: &mut Values) {
        let scene = &self.scene;
        for (i, v) in VARIABLES.iter().enumerate() {
            let vr = i as u32;
            match v.link {
                SceneLink::Real(_, get, _) => values.put_real(RealVr(vr), get(scene)),
                SceneLink::Boolean(_, get, _) => values.put_boolean(BooleanVr(vr), get(scene)),
                SceneLink::ScreenReal(_, get, _) => match (scene.screens.first(), v.start) {
                    (Some(sc), _) => values.put_real(RealVr(vr), get(sc)),
                    (None, Start::Real(x)) => values.put_real(RealVr(vr), x),
                    _ => {}
                },
                _ => {}
            }
        }
    }

    /// Outputs are evaluated lazily, on fmi2GetReal, and only the groups asked for: forces are
    /// cheap, the D14 probes scan the particles, so a host reading only Fx pays nothing for the
    /// wave heights.
    fn update_outputs(&mut self, requested: &[usize], values: &mut Values) {
        let wants = |vrs: &[RealVr]| {
            requested
                .iter()
                .any(|&i| vrs.iter().any(|v| v.index() == i))
        };
        if self.outputs_dirty[FORCES] && wants(&[FX, FZ]) {
            let f = self.solver.force();
            values.put_real(FX, f.fx);
            values.put_real(FZ, f.fz);
            self.outputs_dirty[FORCES] = false;
        }
        let want_eta = wants(&ETA);
        self.probes_read |= want_eta;
        if self.outputs_dirty[PROBES] && want_eta {
            self.solver.probe_elevations_into(&mut self.eta);
            self.set_eta(values);
        }
        if self.outputs_dirty[CONTAINMENT] && wants(&[FLUID_INSIDE]) {
            values.put_real(FLUID_INSIDE, self.solver.fluid_inside());
            self.outputs_dirty[CONTAINMENT] = false;
        }
    }

    /// Checks the cost, then advances the solver on its own grid of internal steps dt
    /// (`Solver::advance`, docs/fmu.md "Communication step size"): the outputs change only when
    /// an internal step completes.
    fn do_step(
        &mut self,
        _t: f64,
        h: f64,
        values: &mut Values,
        log: &Logger,
    ) -> Result<(), StepFailure> {
        let (ax, az) = (values.real(AX), values.real(AZ));
        let solver = &mut self.solver;
        let (steps, bound) = (solver.steps_for(h), max_steps_per_do_step(solver.n_fluid()));
        if steps > bound {
            // beyond the counter's range (it saturates), the count as a float
            let (count, steps) = match steps {
                u64::MAX => (format!("{:.3e}", h / solver.dt()), h / solver.dt()),
                n => (n.to_string(), n as f64),
            };
            return Err(StepFailure::Refused(format!(
                "communicationStepSize = {} s needs {count} internal steps of dt = {} s ({:.3e} particle-steps for {} fluid particles); one doStep may take at most {bound} internal steps ({MAX_PARTICLE_STEPS_PER_DO_STEP} particle-steps), i.e. communicationStepSize <= {:.4e} s: use shorter communication steps or a larger dt",
                num(h),
                num(solver.dt()),
                steps * solver.n_fluid() as f64,
                solver.n_fluid(),
                bound as f64 * solver.dt()
            )));
        }
        // The whole doStep runs inside the calling thread's pool, on the calling thread itself
        // (`crate::pool`), so the parallel regions of every SPH step fork from the host's thread
        // with no hand-over to a pool thread and back (docs/fmu.md, "Threads").
        let (probes, eta) = (self.probes_read, &mut self.eta);
        let stepped: Result<(u64, bool), StepError> = crate::pool::run(|| {
            let completed = solver.advance(h, BaseAccel { ax, az })?;
            // the same values the host would get at its read
            let read = probes && completed > 0;
            if read {
                solver.probe_elevations_into(eta);
            }
            Ok((completed, read))
        });
        match stepped {
            Ok((completed, eta)) => {
                if let Some(note) = self.solver.take_thread_note() {
                    log.event(&note);
                }
                // a doStep ending inside the pending internal step leaves the outputs as they were
                if completed > 0 {
                    self.outputs_dirty = [true; 3];
                    self.probes_read = false;
                    if eta {
                        self.set_eta(values);
                    }
                }
                Ok(())
            }
            // `Solver::advance` put the solver back to the call's start: the outputs are
            // evaluated again from it, i.e. they are those of fmi2LastSuccessfulTime
            Err(e) => {
                self.outputs_dirty = [true; 3];
                Err(StepFailure::Failed(e.to_string()))
            }
        }
    }

    fn fingerprint(&self) -> u64 {
        self.scene_hash
    }

    fn save(&self) -> Result<SolverState, String> {
        self.solver.try_state().map_err(|e| e.to_string())
    }

    fn restore(&mut self, state: &SolverState) -> Result<(), String> {
        let solver = &mut self.solver;
        crate::pool::run(|| solver.set_state(state))?;
        self.outputs_dirty = [true; 3];
        Ok(())
    }
}

/// What the `scene` parameter holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SceneSource<'a> {
    /// Empty (or blank): the default T3 tank with screens.
    Default,
    /// TOML text.
    Toml(&'a str),
    /// A file name: in the FMU's resources, an absolute path or a `file:` URI.
    File(&'a str),
}

/// Read the `scene` parameter by its content: text with a line break, a `[` or an `=` is TOML
/// (`"[tank]\nlength = 1.2"`, or on one line `"tank.length = 1.2"`), blank text is the default
/// scene, anything else is a file name (trimmed), so a file whose name contains `[` or `=`
/// cannot be named here.
pub fn scene_source(s: &str) -> SceneSource<'_> {
    if s.contains(['\n', '\r', '[', '=']) {
        SceneSource::Toml(s)
    } else if s.trim().is_empty() {
        SceneSource::Default
    } else {
        SceneSource::File(s.trim())
    }
}

/// Parse the `screens` parameter: fractions of L separated by commas or semicolons (or, without
/// either, by blanks), blanks around them ignored; "" = none. An empty entry (`"0.4,,0.6"`, a
/// trailing comma) is an error; duplicates are refused by the scene validation.
pub fn parse_screens(s: &str) -> Result<Vec<f64>, String> {
    if s.trim().is_empty() {
        return Ok(Vec::new());
    }
    let entries: Vec<&str> = if s.contains([',', ';']) {
        s.split([',', ';']).map(str::trim).collect()
    } else {
        s.split_whitespace().collect()
    };
    entries
        .iter()
        .enumerate()
        .map(|(k, t)| {
            if t.is_empty() {
                return Err(format!(
                    "entry {} of \"{s}\" is empty (expected fractions of L such as \"0.4,0.6\")",
                    k + 1
                ));
            }
            t.parse::<f64>().map_err(|_| {
                format!("'{t}' in \"{s}\" is not a number (expected e.g. \"0.4,0.6\")")
            })
        })
        .collect()
}

/// The scene the parameters describe (docs/fmu.md, "Parameter precedence"): the `scene` parameter — TOML
/// text or a file ([`scene_source`]) — (or `Scene::t3_with_screens()` without one) is the
/// base; every scalar parameter the host set overrides it (without a scene every parameter
/// applies, so the defaults of the variable table rule); a non-empty `preset` finally
/// overrides dp and dt. Invalid values give one error listing every problem, each naming its
/// variable.
pub fn scene_of(values: &Values, log: &Logger, resources: &Resources) -> Result<Scene, String> {
    let mut problems: Vec<String> = Vec::new();
    let (mut scene, from_scene) = match scene_source(values.string(SCENE)) {
        SceneSource::Default => (Scene::t3_with_screens(), false),
        SceneSource::Toml(text) => {
            let s = Scene::from_toml(text).map_err(|e| format!("scene (TOML text): {e}"))?;
            log.event(&format!(
                "scene from the TOML text of the scene parameter ({} bytes)",
                text.len()
            ));
            (s, true)
        }
        SceneSource::File(name) => {
            let path = resources.path(name).map_err(|e| format!("scene: {e}"))?;
            let s = Scene::from_file(&path).map_err(|e| format!("scene: {e}"))?;
            log.event(&format!("scene file {}", path.display()));
            (s, true)
        }
    };
    for (i, v) in VARIABLES.iter().enumerate() {
        if v.causality != Causality::Parameter || (from_scene && !values.set_by_host(i)) {
            continue;
        }
        let vr = i as u32;
        // a host value that changes the scene's (with a scene only): one line, naming both; the
        // values are formatted only when there is a scene to override
        let overrides = |host: &dyn Fn() -> String, field: &str, was: &dyn Fn() -> String| {
            if !from_scene {
                return;
            }
            let (host, was) = (host(), was());
            if host != was {
                log.event(&format!(
                    "host value {} = {host} overrides scene {field} = {was}",
                    v.name
                ));
            }
        };
        let unit = match v.unit {
            Some(u) if u != "1" => format!(" {u}"),
            _ => String::new(),
        };
        match v.link {
            SceneLink::Real(set, get, field) => {
                let x = values.real(RealVr(vr));
                let with = |x: f64| format!("{}{unit}", num(x));
                overrides(&|| with(x), field, &|| with(get(&scene)));
                set(&mut scene, x)
            }
            SceneLink::Boolean(set, get, field) => {
                let b = values.boolean(BooleanVr(vr));
                overrides(&|| b.to_string(), field, &|| get(&scene).to_string());
                set(&mut scene, b)
            }
            SceneLink::ScreenReal(set, get, field) => {
                let x = values.real(RealVr(vr));
                for (k, sc) in scene.screens.iter_mut().enumerate() {
                    let at = field.replace("[]", &format!("[{k}]"));
                    overrides(&|| num(x).to_string(), &at, &|| num(get(sc)).to_string());
                    set(sc, x);
                }
            }
            SceneLink::Screens(field) => match parse_screens(values.string(StringVr(vr))) {
                Ok(xs) => {
                    let at = |xs: &mut dyn Iterator<Item = f64>| {
                        let xs: Vec<String> = xs.map(|x| num(x).to_string()).collect();
                        format!("[{}] L", xs.join(", "))
                    };
                    overrides(&|| at(&mut xs.iter().copied()), field, &|| {
                        at(&mut scene.screens.iter().map(|sc| sc.x))
                    });
                    scene.screens = xs.into_iter().map(|x| screen_at(x, values)).collect()
                }
                Err(e) => problems.push(format!("screens: {e}")),
            },
            SceneLink::Preset(field) => {
                let p = values.string(StringVr(vr)).trim();
                let quoted = |p: Option<&str>| format!("{:?}", p.unwrap_or(""));
                overrides(&|| quoted(Some(p)), field, &|| {
                    quoted(scene.numerics.preset.as_deref())
                });
                scene.numerics.preset = (!p.is_empty()).then(|| p.to_string());
            }
            SceneLink::Scene(_) | SceneLink::None => {}
        }
    }
    // Without a scene and without a host setting, dt is the variable table's start value: like
    // a preset's, it is the largest step, capped at the tank's stable step.
    let dt_is_start = !from_scene && !values.set_by_host(DT.index());
    let resolved = match scene.resolved_noting() {
        Ok((mut r, note)) => {
            let note = match note {
                None if dt_is_start && r.numerics.preset.is_none() => {
                    r.cap_dt("the default dt (variable dt)")
                }
                n => n,
            };
            if let Some(n) = note {
                log.warning(&n);
            }
            r
        }
        Err(e) => {
            problems.extend(problem_lines(&e.0));
            scene.numerics.preset = None;
            scene.clone()
        }
    };
    if let Err(e) = resolved.validate() {
        problems.extend(problem_lines(&e.0));
    }
    if problems.is_empty() {
        Ok(resolved)
    } else {
        Err(invalid(problems))
    }
}

/// The warning for a scene with fewer probes than wave-height outputs (D14): the outputs
/// beyond its probes read 0 for ever.
fn outputs_without_probes(probes: usize) -> Option<String> {
    let idle: Vec<&str> = ETA[probes.min(ETA.len())..]
        .iter()
        .map(|vr| VARIABLES[vr.index()].name)
        .collect();
    let has = match probes {
        0 => "no probes".to_string(),
        1 => "1 probe".to_string(),
        n => format!("{n} probes"),
    };
    (!idle.is_empty()).then(|| {
        format!(
            "the scene has {has} (probes.x): the wave-height output{} {} read{} 0 at every step",
            if idle.len() == 1 { "" } else { "s" },
            idle.join(", "),
            if idle.len() == 1 { "s" } else { "" }
        )
    })
}

/// The scenes of the FMU's start values with the `preset` parameter empty and at every preset:
/// the scenes whose equilibrium starts the package stores (docs/fmu.md#stored-starts).
pub fn default_scenes() -> Result<Vec<Scene>, String> {
    let log = Logger::new(crate::MODEL_IDENTIFIER, None, false);
    let presets = std::iter::once("").chain(tld_solver::scene::PRESETS.iter().map(|p| p.name));
    presets
        .map(|name| {
            let mut v = Values::start(&VARIABLES);
            v.host_string(vars::PRESET, name);
            scene_of(&v, &log, &Resources::default())
        })
        .collect()
}

/// Directory of the stored starts in the FMU's resources (docs/fmu.md#stored-starts).
pub const STORED_STARTS_DIR: &str = "start";

/// Where an instance looks for its scene's stored start before the start cache:
/// `resources/start/`, when the host gave the resources.
fn stored_place(resources: &Resources) -> Option<Place> {
    resources.dir().map(|d| Place {
        dir: d.join(STORED_STARTS_DIR),
        file: "the stored start",
        name: "the resources",
    })
}

/// A screen at `x` (fraction of L) with the current values of the per-screen parameters (Cl,
/// Cm), whether or not the host set them.
fn screen_at(x: f64, values: &Values) -> Screen {
    let mut sc = Screen {
        x,
        ..Screen::default()
    };
    for (i, v) in VARIABLES.iter().enumerate() {
        if let SceneLink::ScreenReal(set, _, _) = v.link {
            set(&mut sc, values.real(RealVr(i as u32)));
        }
    }
    sc
}

/// The validation problems of a scene, each naming its variable if the FMU has one.
fn problem_lines(p: &[tld_solver::SceneProblem]) -> Vec<String> {
    p.iter()
        .map(|p| match vars::var_for_scene_field(&p.field) {
            Some(v) => format!("{v} ({}): {}", p.field, p.reason),
            None => format!("scene {}: {}", p.field, p.reason),
        })
        .collect()
}

/// The one error of invalid parameters, one problem a line.
fn invalid(problems: Vec<String>) -> String {
    format!(
        "invalid parameters ({} problem{}):\n  {}",
        problems.len(),
        if problems.len() == 1 { "" } else { "s" },
        problems.join("\n  ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::checksum::checksum;
    use crate::model_description::guid;
    use crate::testing::initialised_component;
    use crate::vars::{CEILING, DP, H_DEPTH, H_TANK, L, PRESET, SCREENS};
    use crate::Component as Instance;

    /// The values of a fresh instance with the host settings `f` applied.
    fn values(f: impl FnOnce(&mut Values)) -> Values {
        let mut v = Values::start(&VARIABLES);
        f(&mut v);
        v
    }

    fn scene(v: &Values) -> Result<Scene, String> {
        let log = Logger::new("t", None, false);
        scene_of(v, &log, &Resources::default())
    }

    #[test]
    fn screens_parse() {
        assert_eq!(parse_screens("0.4,0.6").unwrap(), vec![0.4, 0.6]);
        assert_eq!(parse_screens(" 0.5 ").unwrap(), vec![0.5]);
        assert!(parse_screens("").unwrap().is_empty());
        assert!(parse_screens("0.4,x").is_err());
        assert_eq!(parse_screens("0.4 0.6").unwrap(), vec![0.4, 0.6]);
        assert_eq!(parse_screens("0.4; 0.6").unwrap(), vec![0.4, 0.6]);
        for empty in ["0.4,,0.6", "0.4,", ",0.4", "0.4, ,0.6"] {
            let e = parse_screens(empty).unwrap_err();
            assert!(e.contains("empty"), "{empty}: {e}");
        }
    }

    #[test]
    fn duplicate_screens_are_refused() {
        let e = scene(&values(|v| {
            v.host_string(SCREENS, "0.4,0.4");
        }))
        .unwrap_err();
        assert!(
            e.contains("screens (screens[1].x)") && e.contains("double the loss"),
            "{e}"
        );
        let e = scene(&values(|v| {
            v.host_string(SCREENS, "0.4,,0.6");
        }))
        .unwrap_err();
        assert!(e.contains("empty"), "{e}");
    }

    #[test]
    fn invalid_parameters_are_all_listed_by_variable() {
        let e = scene(&values(|v| {
            v.host_real(DP, -1.0);
            v.host_real(H_DEPTH, 0.5);
            v.host_boolean(CEILING, true);
            v.host_string(SCREENS, "0.4,1.3");
        }))
        .unwrap_err();
        assert_names(
            &e,
            &[
                "dp (numerics.dp)",
                "h (tank.depth)",
                "screens (screens[1].x)",
            ],
        );
    }

    /// Every one of `needles` is in the error `e`.
    fn assert_names(e: &str, needles: &[&str]) {
        for needle in needles {
            assert!(e.contains(needle), "{needle} missing in {e}");
        }
    }

    /// A negative Cm, a dt below `MIN_DT` and screens within one dp of an end wall are refused,
    /// all at once, each naming its variable and the reason; a dt at the floor is accepted.
    #[test]
    fn cm_dt_floor_and_screens_at_the_walls_are_checked() {
        let e = scene(&values(|v| {
            v.host_real(crate::vars::CM, -1.0);
            v.host_real(DT, 5e-324);
            v.host_string(SCREENS, "0.001,0.5,0.999");
        }))
        .unwrap_err();
        let needles = [
            "Cm (screens[0].cm): must be finite and >= 0, got -1",
            "dt (numerics.dt): dt = ",
            "below the smallest internal step 1e-9 s",
            "screens (screens[0].x): screen at 0.001 L",
            "from the left wall",
            "screens (screens[2].x): screen at 0.999 L",
            "from the right wall",
        ];
        assert_names(&e, &needles);
        assert!(!e.contains("screens[1].x"), "{e}");
        let s = scene(&values(|v| {
            v.host_real(DP, 0.02);
            v.host_real(DT, tld_solver::MIN_DT);
            v.host_string(SCREENS, "0.021,0.979");
        }))
        .unwrap();
        assert_eq!(s.numerics.dt, 1e-9);
    }

    /// A scene with fewer probes than wave-height outputs: the warning names the outputs that
    /// read 0.
    #[test]
    fn outputs_beyond_the_probes_are_reported() {
        assert_eq!(
            outputs_without_probes(0).unwrap(),
            "the scene has no probes (probes.x): the wave-height outputs eta_left, eta_center, \
             eta_right read 0 at every step"
        );
        assert_eq!(
            outputs_without_probes(2).unwrap(),
            "the scene has 2 probes (probes.x): the wave-height output eta_right reads 0 at \
             every step"
        );
        assert_eq!(outputs_without_probes(3), None);
        assert_eq!(outputs_without_probes(5), None);
    }

    /// A doStep whose internal-step count saturates the counter says how many steps it needs
    /// as a float, not as the counter's maximum.
    #[test]
    fn a_step_count_beyond_the_counter_is_reported_as_a_float() {
        let mut i = coarse();
        let e = i.do_step(0.0, 1e300).unwrap_err();
        assert!(!e.contains(&u64::MAX.to_string()), "{e}");
        assert!(e.contains("needs 2.000e303 internal steps"), "{e}");
    }

    /// Very large and very small numbers appear in messages in exponent form, so no message
    /// spells out hundreds of digits: a doStep of 1e300 s, a tank 1e-300 m long, dt = 5e-324 s,
    /// a startTime of 1e300 s.
    #[test]
    fn messages_show_extreme_numbers_compactly() {
        let e = coarse().do_step(0.0, 1e300).unwrap_err();
        assert!(e.contains("communicationStepSize = 1e300 s"), "{e}");
        let e = coarse().do_step(0.0, -1e300).unwrap_err();
        assert!(e.contains("got -1e300"), "{e}");
        let mut messages = vec![e];
        messages.push(
            scene(&values(|v| {
                v.host_real(L, 1e-300);
            }))
            .unwrap_err(),
        );
        let e = scene(&values(|v| {
            v.host_real(DT, 5e-324);
            v.host_real(L, 1e300);
        }))
        .unwrap_err();
        assert!(e.contains("dt = 5e-324 s") && e.contains("1e300"), "{e}");
        messages.push(e);
        messages.push(started(1e300, None).err().unwrap_or_default());
        for m in &messages {
            for line in m.lines() {
                assert!(line.len() < 400, "{} characters: {line}", line.len());
            }
        }
    }

    /// The deep tank of Faltinsen et al. (2000): at dp 7 mm the default dt (0.5 ms) exceeds
    /// the stable step 0.1 h / sqrt(g h) = 0.403 ms, so the step is capped at 0.40 ms (logged);
    /// a dt the host set stays its choice and is refused.
    #[test]
    fn the_default_dt_is_capped_in_a_deep_tank_a_host_dt_is_not() {
        let deep = |v: &mut Values| {
            v.host_real(L, 1.73);
            v.host_real(H_DEPTH, 0.6);
            v.host_real(H_TANK, 1.02);
        };
        let s = scene(&values(deep)).unwrap();
        assert_eq!(s.numerics.dt, 4.0e-4);
        let e = scene(&values(|v| {
            deep(v);
            v.host_real(DT, 5.0e-4);
        }))
        .unwrap_err();
        assert!(
            e.contains("dt (numerics.dt)") && e.contains("stability limit"),
            "{e}"
        );
        let s = scene(&values(|v| {
            deep(v);
            v.host_string(PRESET, "standard");
            v.host_real(DT, 5.0e-4);
        }))
        .unwrap();
        assert_eq!(s.numerics.dt, 4.0e-4, "the preset's dt is capped too");
    }

    #[test]
    fn the_stored_starts_are_those_of_the_start_values_at_every_preset() {
        let scenes = default_scenes().unwrap();
        assert_eq!(scenes[0], scene(&values(|_| {})).unwrap());
        let presets: Vec<_> = scenes[1..]
            .iter()
            .map(|s| s.numerics.preset.clone())
            .collect();
        let names: Vec<_> = tld_solver::scene::PRESETS
            .map(|p| Some(p.name.to_string()))
            .into();
        assert_eq!(presets, names);
        let mut stored: Vec<_> = scenes.iter().map(tld_solver::start::stored_name).collect();
        assert!(stored.iter().all(Option::is_some));
        assert_eq!(
            stored[0], stored[2],
            "the empty preset is the standard liquid"
        );
        stored.sort();
        stored.dedup();
        assert_eq!(stored.len(), 4);
    }

    #[test]
    fn defaults_are_t3_with_screens() {
        let s = scene(&values(|_| {})).unwrap();
        assert_eq!(s, Scene::t3_with_screens().resolved().unwrap());
    }

    #[test]
    fn host_scalars_override_scene_file_and_preset_overrides_dp() {
        let dir = tempfile::tempdir().unwrap();
        let mut base = Scene::default();
        base.tank.length = 1.2;
        base.tank.depth = 0.1;
        base.screens = vec![Screen {
            x: 0.5,
            cl: 3.0,
            ..Screen::default()
        }];
        std::fs::write(dir.path().join("s.toml"), base.to_toml()).unwrap();
        let uri = format!("file://{}", dir.path().display());
        let log = Logger::new("t", None, false);
        let resources = Resources::at(Some(&uri), &log);
        let v = values(|v| {
            v.host_string(SCENE, "s.toml");
            v.host_string(PRESET, "draft");
            v.host_real(H_DEPTH, 0.12);
        });
        let s = scene_of(&v, &log, &resources).unwrap();
        assert_eq!(s.tank.length, 1.2); // from the file
        assert_eq!(s.tank.depth, 0.12); // host override
        assert_eq!(s.screens.len(), 1); // the file's screens, Cl not set by the host
        assert_eq!(s.screens[0].cl, 3.0);
        assert_eq!(s.numerics.dp, 0.010); // preset draft
    }

    #[test]
    fn the_scene_parameter_is_toml_text_or_a_file_name() {
        assert_eq!(scene_source(""), SceneSource::Default);
        assert_eq!(scene_source("  "), SceneSource::Default);
        assert_eq!(scene_source(" my.toml "), SceneSource::File("my.toml"));
        assert_eq!(
            scene_source("/abs/s.toml"),
            SceneSource::File("/abs/s.toml")
        );
        for toml in ["[tank]\nlength = 1.2", "tank.length = 1.2", "[walls]", "\n"] {
            assert_eq!(scene_source(toml), SceneSource::Toml(toml));
        }
        let s = scene(&values(|v| {
            v.host_string(SCENE, "[tank]\nlength = 1.2\n[[screens]]\nx = 0.5\n");
        }))
        .unwrap();
        assert_eq!(s.tank.length, 1.2);
        assert_eq!(s.screens.len(), 1);
        let e = scene(&values(|v| {
            v.host_string(SCENE, "[tank]\nlenght = 1.2");
        }))
        .unwrap_err();
        assert!(e.contains("TOML text") && e.contains("lenght"), "{e}");
    }

    /// Without screens, Cl and Cm read back their start values; with screens, the screens'.
    #[test]
    fn per_screen_parameters_read_back_the_first_screen_or_their_start() {
        let run = |screens: &str| {
            let mut i = initialised_component(
                "t",
                &[(DP, 0.014), (crate::vars::CL, 3.5)],
                &[(SCREENS, screens)],
            );
            let mut cl = [0.0];
            i.get_real(&[crate::vars::CL.vr()], &mut cl).unwrap();
            cl[0]
        };
        assert_eq!(run("0.5"), 3.5);
        assert_eq!(run(""), 2.16);
    }

    /// The wave heights a host reads are the same bits whether they were evaluated inside the
    /// doStep (the host read them the step before) or at the read (it did not), with steps of
    /// dt and with steps that end inside an internal step (no new outputs).
    #[test]
    fn eta_read_every_step_equals_eta_read_once() {
        let eta = ETA.map(|v| v.vr());
        let run = |read_every_step: bool, steps: &[f64]| {
            let mut i = initialised_component("t", &[(DP, 0.014), (DT, 1e-3)], &[]);
            let mut out = [0.0; 3];
            let mut t = 0.0f64;
            for k in 0..200 {
                let h = steps[k % steps.len()];
                let ax = 0.5 * (5.0 * t).sin();
                i.set_real(&[AX.vr()], &[ax]).unwrap();
                i.do_step(t, h).unwrap();
                t += h;
                if read_every_step {
                    i.get_real(&eta, &mut out).unwrap();
                }
            }
            i.get_real(&eta, &mut out).unwrap();
            out.map(f64::to_bits)
        };
        for steps in [&[1e-3][..], &[1e-3, 1e-4, 2e-4, 1.7e-3]] {
            let (every, once) = (run(true, steps), run(false, steps));
            assert_eq!(every, once, "steps {steps:?}");
            assert!(f64::from_bits(every[0]) != 0.0);
        }
    }

    /// A coarse instance (dp = 14 mm) after initialization.
    fn coarse() -> Instance {
        initialised_component("t", &[(DP, 0.014)], &[])
    }

    #[test]
    fn state_bytes_roundtrip_and_checks() {
        let mut i = coarse();
        i.set_real(&[AX.vr()], &[0.3]).unwrap();
        i.do_step(0.0, 0.01).unwrap();
        let st = i.get_state().unwrap();
        let b = st.to_bytes();
        let back = Instance::state_from_bytes(&b).unwrap();
        assert_eq!(back.to_bytes(), b);
        assert!(Instance::state_from_bytes(&b[..b.len() - 1]).is_err());
        let mut bad = b.clone();
        bad[0] = b'X';
        assert!(Instance::state_from_bytes(&bad).is_err());
        let mut bad = b.clone();
        bad[24] ^= 1; // inside the GUID
        assert!(Instance::state_from_bytes(&bad)
            .unwrap_err()
            .contains("checksum"));
        reseal(&mut bad);
        assert!(Instance::state_from_bytes(&bad)
            .unwrap_err()
            .contains("GUID"));
    }

    /// After a failed doStep (the time-step limit still broken, particles out of the simulated
    /// domain) the outputs are those of fmi2LastSuccessfulTime, the state the instance gives is
    /// that one, saved as stepComplete: it restores, into this instance and into a fresh one,
    /// and the steps from it are those of an instance that never took the failed step.
    #[test]
    fn a_failed_step_leaves_the_outputs_and_the_state_of_the_last_successful_step() {
        let all: Vec<u32> = [FX, FZ, FLUID_INSIDE]
            .iter()
            .chain(&ETA)
            .map(|v| v.vr())
            .collect();
        let make = || {
            let mut i = initialised_component(
                "t",
                &[(DP, 0.02), (DT, 1e-3)],
                &[(SCENE, "[initial]\nsettle = 0.0\n")],
            );
            i.set_real(&[AX.vr()], &[0.5]).unwrap();
            i.do_step(0.0, 0.0105).unwrap();
            i
        };
        let read = |i: &mut Instance| {
            let mut out = vec![0.0; all.len()];
            i.get_real(&all, &mut out).unwrap();
            out.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        };
        let go_on = |i: &mut Instance| {
            i.set_real(&[AX.vr()], &[0.5]).unwrap();
            i.do_step(0.0105, 0.0095).unwrap();
            read(i)
        };
        let straight = go_on(&mut make());
        for (ax, needle) in [
            (1e4, "time-step limit"),
            (1e6, "outside the simulated domain"),
        ] {
            let mut i = make();
            let before = read(&mut i);
            i.set_real(&[AX.vr()], &[ax]).unwrap();
            let e = i.do_step(0.0105, 0.01).unwrap_err();
            assert!(e.contains(needle), "{e}");
            assert_eq!(i.mode(), crate::shell::modes::Mode::StepFailed);
            assert_eq!(i.time(), 0.0105);
            assert_eq!(
                read(&mut i),
                before,
                "ax = {ax}: the outputs of the last step"
            );
            let st = i.get_state().unwrap();
            let bytes = st.to_bytes();
            let mut fresh = Instance::new("t", None, None, false);
            fresh.set_real(&[DP.vr(), DT.vr()], &[0.02, 1e-3]).unwrap();
            fresh
                .set_string(&[SCENE.vr()], &["[initial]\nsettle = 0.0\n".into()])
                .unwrap();
            fresh
                .set_state(&Instance::state_from_bytes(&bytes).unwrap())
                .unwrap();
            i.set_state(&st).unwrap();
            for j in [&mut i, &mut fresh] {
                assert_eq!(j.mode(), crate::shell::modes::Mode::StepComplete);
                assert_eq!(j.time(), 0.0105);
                assert_eq!(go_on(j), straight, "ax = {ax}");
            }
        }
    }

    /// Recompute the checksum of a serialized state (its last 8 bytes).
    fn reseal(b: &mut [u8]) {
        let n = b.len() - 8;
        let sum = checksum(&b[..n]);
        b[n..].copy_from_slice(&sum.to_le_bytes());
    }

    /// States whose checksum is right but whose content is not are refused, naming the problem:
    /// NaN time or input, an unknown mode, a particle outside the tank, other parameters.
    #[test]
    fn sealed_states_with_bad_content_are_refused() {
        let mut i = coarse();
        i.do_step(0.0, 0.01).unwrap();
        let b = i.get_state().unwrap().to_bytes();
        let g = guid().len();
        // offsets: magic 8, version 4, size 8, GUID length 4 + GUID, fingerprint 8, mode 1,
        // time 8, input count 4, inputs 2 x 8, solver length 8, solver bytes
        let mode = 8 + 4 + 8 + 4 + g + 8;
        let time = mode + 1;
        let input = time + 8 + 4;
        let solver = input + 16 + 8;
        let x0 = solver + 8 + 5 * 8 + 8 + 4 * 8 + 4 * 8;
        let cases: [(usize, &[u8], &str); 5] = [
            (time, &f64::NAN.to_le_bytes(), "time"),
            (input + 8, &f64::INFINITY.to_le_bytes(), "input"),
            (mode, &[7], "mode 7"),
            (
                x0 + 8 * 5,
                &1e9f64.to_le_bytes(),
                "outside the simulated domain",
            ),
            (time - 9, &[0xff; 8], "different parameters"),
        ];
        for (off, bytes, needle) in cases {
            let mut bad = b.clone();
            bad[off..off + bytes.len()].copy_from_slice(bytes);
            reseal(&mut bad);
            let e = match Instance::state_from_bytes(&bad) {
                Err(e) => e,
                // the fingerprint is checked against the instance on fmi2SetFMUstate
                Ok(st) => i.set_state(&st).unwrap_err(),
            };
            assert!(e.contains(needle), "{needle}: {e}");
        }
    }

    /// A coarse instance (dp = 20 mm, dt = 1 ms, from the lattice) of the experiment `start`,
    /// `stop`; the error of fmi2ExitInitializationMode if it refuses.
    fn started(start: f64, stop: Option<f64>) -> Result<Instance, String> {
        let mut i = Instance::new("t", None, None, false);
        i.setup_experiment(start, stop)?;
        i.set_real(&[DP.vr(), DT.vr()], &[0.02, 1e-3])?;
        i.set_string(&[SCENE.vr()], &["[initial]\nsettle = 0.0\n".into()])?;
        i.enter_initialization()?;
        i.exit_initialization()?;
        Ok(i)
    }

    /// The communication point must continue from the FMU time within a few spacings of doubles
    /// and 1e-9 of the step, whatever the magnitude of the time: at an epoch-like start (1.7e9 s)
    /// a 1 s gap is refused (it was within the tolerance relative to |t|), and the host's own
    /// rounding (`t0 + k h` against the FMU's `t + h`) is accepted.
    #[test]
    fn the_communication_point_tolerance_does_not_grow_with_the_time() {
        let t0 = 1.7e9;
        let mut i = started(t0, None).unwrap();
        i.do_step(t0, 0.01).unwrap();
        let e = i.do_step(t0 + 0.01 + 1.0, 0.01).unwrap_err();
        assert!(e.contains("does not continue"), "{e}");
        let e = i.do_step(t0 + 0.01 + 1e-5, 0.01).unwrap_err();
        assert!(e.contains("does not continue"), "{e}");
        for k in 1..200 {
            // the host's time as t0 + k h, the FMU's as the sum of the steps
            i.do_step(t0 + k as f64 * 0.01, 0.01).unwrap();
        }
        let mut i = started(0.0, None).unwrap();
        let mut t = 0.0;
        for k in 0..300 {
            let h = [1e-3, 3.7e-4, 2.2e-3][k % 3];
            i.do_step(t, h).unwrap();
            t += h;
        }
        assert!(
            i.do_step(t + 1e-9, 1e-3).is_err(),
            "1e-9 s off at t = {t} s"
        );
        let k = 10_000;
        let mut i = started(0.0, None).unwrap();
        for j in 0..k {
            i.do_step(j as f64 * 1e-4, 1e-4).unwrap();
        }
    }

    /// A startTime (or stopTime) near which doubles are too far apart for the internal step is
    /// refused at fmi2ExitInitializationMode naming it (at 1e308 s, t + h is t: the FMU time
    /// would never advance); the instance is then in the error mode.
    #[test]
    fn a_start_time_the_internal_step_cannot_follow_is_refused() {
        for (start, stop, name) in [
            (1e308, None, "startTime = 1e308 s"),
            (1e13, None, "startTime = 1e13 s"),
            (0.0, Some(1e15), "stopTime = 1e15 s"),
        ] {
            let e = started(start, stop).err().unwrap_or_default();
            assert!(e.contains(name) && e.contains("too large"), "{name}: {e}");
        }
        let mut i = Instance::new("t", None, None, false);
        i.setup_experiment(1e308, None).unwrap();
        i.set_real(&[DP.vr(), DT.vr()], &[0.02, 1e-3]).unwrap();
        i.enter_initialization().unwrap();
        assert!(i.exit_initialization().is_err());
        assert_eq!(i.mode(), crate::shell::modes::Mode::Error);
        // an epoch-like start resolves dt = 1 ms (doubles 2.4e-7 s apart there)
        let mut i = started(1.7e9, Some(1.7e9 + 10.0)).unwrap();
        i.do_step(1.7e9, 0.01).unwrap();
    }

    /// Inputs and parameters refused by the shell, each naming the variable, and communication
    /// points that do not continue.
    #[test]
    fn bad_values_and_communication_points() {
        let mut i = Instance::new("t", None, None, false);
        assert!(i
            .set_real(&[AX.vr()], &[f64::NAN])
            .unwrap_err()
            .contains("ax"));
        assert!(i.set_real(&[FX.vr()], &[1.0]).is_err());
        let mut i = coarse();
        assert!(i
            .set_real(&[DP.vr()], &[0.01])
            .unwrap_err()
            .contains("fixed"));
        assert!(i.do_step(0.5, 0.01).unwrap_err().contains("continue"));
        assert!(i.do_step(0.0, 0.0).is_err());
        i.do_step(0.0, 0.01).unwrap();
        i.do_step(0.01, 0.003).unwrap();
        assert!((i.time() - 0.013).abs() < 1e-15);
    }
}
