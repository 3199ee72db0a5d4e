//! One FMU instance: the FMI 2.0 co-simulation state machine, parameter resolution into a
//! [`Scene`], the solver, logging through the host callback, and FMU states (DESIGN §2).
//!
//! Everything an instance needs lives in [`Instance`]; there is no global mutable state, so any
//! number of instances run side by side (FMI 2.0 `canBeInstantiatedOnlyOncePerProcess="false"`).
//! The methods here are safe Rust returning `Result<_, String>`; `exports.rs` turns an `Err`
//! into `fmi2Error` plus a log line under `logStatusError`.

use crate::checksum::checksum;
use crate::ffi::*;
use crate::model_description::{guid, DEFAULT_STEP_SIZE};
use crate::vars::{self, Causality, Kind, SceneLink, Value, LOG_CATEGORIES, VARIABLES};
use std::ffi::{CStr, CString};
use std::path::{Path, PathBuf};
use tld_solver::{BaseAccel, Scene, Screen, Solver, SolverState, StepError};

/// Instance modes of the FMI 2.0 co-simulation state machine (spec §4.2.4, figure 9).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// After fmi2Instantiate or fmi2Reset: parameters and inputs may be set.
    Instantiated,
    /// Between fmi2EnterInitializationMode and fmi2ExitInitializationMode.
    Initialization,
    /// Initialised, ready for fmi2DoStep ("slaveInitialized/stepComplete").
    StepComplete,
    /// A doStep failed: outputs may be read; fmi2Reset or fmi2Terminate follow.
    StepFailed,
    /// After fmi2Terminate.
    Terminated,
    /// After an fmi2Error that leaves the instance unusable (e.g. invalid parameters): reset it.
    Error,
    /// After an internal panic (fmi2Fatal): only fmi2FreeInstance is allowed.
    Fatal,
}

/// Every mode but `Fatal`: where fmi2SetDebugLogging and fmi2Reset are allowed.
const NOT_FATAL: &[Mode] = &[
    Mode::Instantiated,
    Mode::Initialization,
    Mode::StepComplete,
    Mode::StepFailed,
    Mode::Terminated,
    Mode::Error,
];

/// A saved FMU state (fmi2GetFMUstate): everything the next step reads.
#[derive(Clone, Debug)]
pub struct SavedState {
    mode: Mode,
    time: f64,
    inputs: Vec<f64>,
    scene_hash: u64,
    solver: SolverState,
}

const STATE_MAGIC: &[u8; 8] = b"TLDFMUst";
const STATE_VERSION: u32 = 2;

/// Index of the categories in [`LOG_CATEGORIES`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    /// `logEvents`.
    Events = 0,
    /// `logStatusWarning`.
    Warning = 1,
    /// `logStatusError`.
    Error = 2,
    /// `logStatusFatal`.
    Fatal = 3,
}

/// Where resources live, from the host's `fmuResourceLocation` URI (FMI 2.0 §2.1.6):
/// `file:///abs`, `file:/abs`, `file://localhost/abs` or a bare absolute path; percent-escapes
/// are decoded. Any other scheme or a relative path is an error.
pub fn resource_dir_from_uri(uri: &str) -> Result<PathBuf, String> {
    let rest = if let Some(r) = uri.strip_prefix("file://") {
        if r.starts_with('/') {
            r
        } else if let Some(r) = r.strip_prefix("localhost") {
            r
        } else {
            return Err(format!(
                "resource location '{uri}': only local file URIs are supported"
            ));
        }
    } else if let Some(r) = uri.strip_prefix("file:") {
        r
    } else if uri.starts_with('/') {
        uri
    } else {
        return Err(format!("resource location '{uri}' is not a file: URI"));
    };
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok());
            match hex {
                Some(b) => {
                    out.push(b);
                    i += 3;
                    continue;
                }
                None => return Err(format!("resource location '{uri}': bad percent-escape")),
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    let path = String::from_utf8(out)
        .map_err(|_| format!("resource location '{uri}' is not UTF-8 after decoding"))?;
    if !path.starts_with('/') {
        return Err(format!("resource location '{uri}' is not an absolute path"));
    }
    Ok(PathBuf::from(path))
}

fn fnv64(bytes: &[u8]) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// An FMU instance (the `fmi2Component` handed to the host is a `Box<Instance>`).
pub struct Instance {
    cookie: u64,
    name: CString,
    logger: Fmi2CallbackLogger,
    env: Fmi2ComponentEnvironment,
    logging_on: bool,
    categories: [bool; LOG_CATEGORIES.len()],
    resource_dir: Option<PathBuf>,
    /// Current mode of the state machine.
    pub mode: Mode,
    values: Vec<Value>,
    set_by_host: Vec<bool>,
    start_time: f64,
    stop_time: Option<f64>,
    time: f64,
    solver: Option<Solver>,
    scene: Option<Scene>,
    scene_hash: u64,
    /// Output groups (forces, probes, containment) not yet evaluated since the last state change.
    outputs_dirty: [bool; 3],
    /// The host read the wave heights since the last doStep: the next doStep evaluates them inside
    /// the thread pool, the probes in parallel (D14), instead of on the host's thread at the read
    /// (a host that never reads them pays nothing).
    probes_read: bool,
    strings: Vec<CString>,
}

/// Bound on the work of one fmi2DoStep, in fluid-particle internal steps (particles x steps,
/// before refinements at the time-step limit): a doStep needing more is refused with fmi2Error
/// before any work, so a tiny dt or a huge communication step cannot hang the host. 1e9 is a
/// few minutes of wall time (about 6e6 particle-steps per second on 2 cores, docs/fmu.md).
pub const MAX_PARTICLE_STEPS_PER_DO_STEP: u64 = 1_000_000_000;

/// Internal steps one doStep may take for `n_fluid` particles ([`MAX_PARTICLE_STEPS_PER_DO_STEP`]).
pub fn max_steps_per_do_step(n_fluid: usize) -> u64 {
    (MAX_PARTICLE_STEPS_PER_DO_STEP / n_fluid.max(1) as u64).max(1)
}

/// Value of the cookie field of a live [`Instance`] (catches some stale or foreign pointers).
pub const COOKIE: u64 = 0x544c_445f_464d_5532; // "TLD_FMU2"

impl Instance {
    /// Create an instance (fmi2Instantiate after the GUID and type checks).
    pub fn new(
        name: &str,
        resource_location: Option<&str>,
        callbacks: Option<Fmi2CallbackFunctions>,
        logging_on: bool,
    ) -> Instance {
        let mut inst = Instance {
            cookie: COOKIE,
            name: CString::new(name.replace('\0', "?")).unwrap_or_default(),
            logger: callbacks.and_then(|c| c.logger),
            env: callbacks.map_or(std::ptr::null_mut(), |c| c.component_environment),
            logging_on,
            categories: [true; LOG_CATEGORIES.len()],
            resource_dir: None,
            mode: Mode::Instantiated,
            values: Vec::new(),
            set_by_host: Vec::new(),
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
            solver: None,
            scene: None,
            scene_hash: 0,
            outputs_dirty: [true; 3],
            probes_read: false,
            strings: Vec::new(),
        };
        inst.reset_values();
        match resource_location {
            None | Some("") => inst.log(
                FMI2_OK,
                Category::Events,
                "no fmuResourceLocation given: scene files need an absolute path",
            ),
            Some(uri) => match resource_dir_from_uri(uri) {
                Ok(dir) => {
                    inst.log(
                        FMI2_OK,
                        Category::Events,
                        &format!("resources at {}", dir.display()),
                    );
                    inst.resource_dir = Some(dir);
                }
                Err(e) => inst.log(
                    FMI2_WARNING,
                    Category::Warning,
                    &format!("{e}; scene files need an absolute path"),
                ),
            },
        }
        inst
    }

    /// Whether this looks like a live instance.
    pub fn is_live(&self) -> bool {
        self.cookie == COOKIE
    }

    /// Mark the instance dead (fmi2FreeInstance) before it is dropped.
    pub fn kill(&mut self) {
        self.cookie = 0;
    }

    fn reset_values(&mut self) {
        self.values = VARIABLES.iter().map(|v| v.start.value(v.kind)).collect();
        self.set_by_host = vec![false; VARIABLES.len()];
        self.solver = None;
        self.scene = None;
        self.scene_hash = 0;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.outputs_dirty = [true; 3];
        self.mode = Mode::Instantiated;
    }

    /// Send a message to the host's logger. Errors and fatal errors are always sent; other
    /// messages only with logging on and their category enabled (fmi2SetDebugLogging). The text
    /// goes as the argument of the format "%s", never as the format itself.
    pub fn log(&self, status: Fmi2Status, category: Category, msg: &str) {
        let always = matches!(category, Category::Error | Category::Fatal);
        if !(always || (self.logging_on && self.categories[category as usize])) {
            return;
        }
        let Some(logger) = self.logger else { return };
        let cat = CString::new(LOG_CATEGORIES[category as usize].0).unwrap_or_default();
        let text = CString::new(msg.replace('\0', "?")).unwrap_or_default();
        // SAFETY: the host promised a valid logger; all strings are NUL-terminated and live
        // for the duration of the call.
        unsafe {
            logger(
                self.env,
                self.name.as_ptr(),
                status,
                cat.as_ptr(),
                c"%s".as_ptr(),
                text.as_ptr(),
            )
        };
    }

    /// Log an error from `func` and return fmi2Error.
    pub fn error(&self, func: &str, msg: &str) -> Fmi2Status {
        self.log(FMI2_ERROR, Category::Error, &format!("{func}: {msg}"));
        FMI2_ERROR
    }

    fn event(&self, msg: &str) {
        self.log(FMI2_OK, Category::Events, msg);
    }

    fn require(&self, func: &str, allowed: &[Mode]) -> Result<(), String> {
        if allowed.contains(&self.mode) {
            Ok(())
        } else {
            let names: Vec<String> = allowed.iter().map(|m| format!("{m:?}")).collect();
            Err(format!(
                "{func} is not allowed in mode {:?} (allowed in: {})",
                self.mode,
                names.join(", ")
            ))
        }
    }

    /// fmi2SetDebugLogging.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Result<(), String> {
        self.require("fmi2SetDebugLogging", NOT_FATAL)?;
        if categories.is_empty() {
            self.logging_on = on;
            self.categories = [on; LOG_CATEGORIES.len()];
            return Ok(());
        }
        let mut unknown = Vec::new();
        for c in categories {
            if c == "logAll" {
                self.categories = [on; LOG_CATEGORIES.len()];
            } else if let Some(i) = LOG_CATEGORIES.iter().position(|(n, _)| n == c) {
                self.categories[i] = on;
            } else {
                unknown.push(c.clone());
            }
        }
        self.logging_on = self.categories.iter().any(|&c| c);
        if unknown.is_empty() {
            Ok(())
        } else {
            let known: Vec<&str> = LOG_CATEGORIES.iter().map(|c| c.0).collect();
            Err(format!(
                "unknown log categor{} {} (known: {})",
                if unknown.len() == 1 { "y" } else { "ies" },
                unknown.join(", "),
                known.join(", ")
            ))
        }
    }

    /// fmi2SetupExperiment.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), String> {
        self.require("fmi2SetupExperiment", &[Mode::Instantiated])?;
        if !start.is_finite() {
            return Err(format!("startTime must be finite, got {start}"));
        }
        if let Some(s) = stop {
            if !(s.is_finite() && s >= start) {
                return Err(format!(
                    "stopTime {s} must be finite and >= startTime {start}"
                ));
            }
        }
        self.start_time = start;
        self.stop_time = stop;
        self.time = start;
        Ok(())
    }

    /// fmi2EnterInitializationMode.
    pub fn enter_initialization(&mut self) -> Result<(), String> {
        self.require("fmi2EnterInitializationMode", &[Mode::Instantiated])?;
        self.mode = Mode::Initialization;
        self.event("entered initialization mode");
        Ok(())
    }

    /// fmi2ExitInitializationMode: resolve the parameters into a scene, validate it (every
    /// problem at once, each naming the variable), build the solver at rest.
    pub fn exit_initialization(&mut self) -> Result<(), String> {
        self.require("fmi2ExitInitializationMode", &[Mode::Initialization])?;
        if let Err(e) = self.ensure_solver() {
            self.mode = Mode::Error;
            return Err(e);
        }
        self.write_back_parameters();
        self.time = self.start_time;
        self.mode = Mode::StepComplete;
        let s = self.solver.as_ref().expect("solver built");
        self.event(&format!(
            "initialized: {} fluid, {} wall, {} screen particles; dp = {} m, dt = {} s; t = {}",
            s.n_fluid(),
            s.n_wall(),
            s.n_screen(),
            self.scene.as_ref().map_or(0.0, |sc| sc.numerics.dp),
            s.dt(),
            self.time
        ));
        let (n, dt) = (s.n_fluid(), s.dt());
        let bound = max_steps_per_do_step(n);
        let cost = format!(
            "cost scale: {n} fluid particles, dt = {dt} s: {:.4e} internal steps ({:.3e} particle-steps) per simulated second; one doStep may take at most {bound} internal steps, i.e. communicationStepSize <= {:.4e} s",
            1.0 / dt,
            n as f64 / dt,
            bound as f64 * dt
        );
        if (bound as f64) * dt < DEFAULT_STEP_SIZE {
            self.log(
                FMI2_WARNING,
                Category::Warning,
                &format!("{cost}: shorter than the default experiment's stepSize {DEFAULT_STEP_SIZE} s (is dt = {dt} s intended?)"),
            );
        } else {
            self.event(&cost);
        }
        Ok(())
    }

    /// Build the solver from the current parameters unless it exists.
    fn ensure_solver(&mut self) -> Result<(), String> {
        if self.solver.is_some() {
            return Ok(());
        }
        let scene = self.resolve_scene()?;
        let solver =
            crate::pool::run(|| Solver::new(&scene)).map_err(|e| describe_problems(&e.0))?;
        if scene.probes.x.len() < 3 {
            self.log(
                FMI2_WARNING,
                Category::Warning,
                &format!(
                    "the scene has {} probes: eta outputs beyond them read 0",
                    scene.probes.x.len()
                ),
            );
        }
        self.scene_hash = fnv64(scene.to_toml().as_bytes());
        self.scene = Some(scene);
        self.solver = Some(solver);
        self.outputs_dirty = [true; 3];
        Ok(())
    }

    fn string_value(&self, name: &str) -> &str {
        match &self.values[vars::vr_of(name) as usize] {
            Value::String(s) => s,
            _ => "",
        }
    }

    /// The scene the parameters describe (precedence, DESIGN §2): the `scene` parameter — TOML
    /// text or a file ([`scene_source`]) — (or `Scene::t3_with_screens()` without one) is the
    /// base; every scalar parameter the host set overrides it (without a scene every parameter
    /// applies, so the defaults of the variable table rule); a non-empty `preset` finally
    /// overrides dp and dt.
    pub fn resolve_scene(&self) -> Result<Scene, String> {
        let mut problems: Vec<String> = Vec::new();
        let (mut scene, from_scene) = match scene_source(self.string_value("scene")) {
            SceneSource::Default => (Scene::t3_with_screens(), false),
            SceneSource::Toml(text) => {
                let s = Scene::from_toml(text).map_err(|e| format!("scene (TOML text): {e}"))?;
                self.event(&format!(
                    "scene from the TOML text of the scene parameter ({} bytes)",
                    text.len()
                ));
                (s, true)
            }
            SceneSource::File(name) => {
                let path = self.scene_path(name)?;
                let s = Scene::from_file(&path).map_err(|e| format!("scene: {e}"))?;
                self.event(&format!("scene file {}", path.display()));
                (s, true)
            }
        };
        let cl = match &self.values[vars::vr_of("Cl") as usize] {
            Value::Real(x) => *x,
            _ => 2.16,
        };
        let cm = match &self.values[vars::vr_of("Cm") as usize] {
            Value::Real(x) => *x,
            _ => 0.0,
        };
        for (i, v) in VARIABLES.iter().enumerate() {
            if v.causality != Causality::Parameter || (from_scene && !self.set_by_host[i]) {
                continue;
            }
            match (v.link, &self.values[i]) {
                (SceneLink::Real(set, _, _), Value::Real(x)) => set(&mut scene, *x),
                (SceneLink::Boolean(set, _, _), Value::Boolean(b)) => set(&mut scene, *b),
                (SceneLink::Special(_), Value::String(s)) if v.name == "screens" => {
                    match parse_screens(s) {
                        Ok(xs) => {
                            scene.screens = xs
                                .into_iter()
                                .map(|x| Screen {
                                    x,
                                    cl,
                                    cm,
                                    ..Screen::default()
                                })
                                .collect()
                        }
                        Err(e) => problems.push(format!("screens: {e}")),
                    }
                }
                (SceneLink::Special(_), Value::String(s)) if v.name == "preset" => {
                    let p = s.trim();
                    scene.numerics.preset = (!p.is_empty()).then(|| p.to_string());
                }
                _ => {}
            }
        }
        let resolved = match scene.resolved() {
            Ok(r) => r,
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
            Err(format!(
                "invalid parameters ({} problem{}):\n  {}",
                problems.len(),
                if problems.len() == 1 { "" } else { "s" },
                problems.join("\n  ")
            ))
        }
    }

    fn scene_path(&self, name: &str) -> Result<PathBuf, String> {
        if name.starts_with("file:") {
            return resource_dir_from_uri(name).map_err(|e| format!("scene: {e}"));
        }
        let p = Path::new(name);
        if p.is_absolute() {
            return Ok(p.to_path_buf());
        }
        match &self.resource_dir {
            Some(d) => Ok(d.join(p)),
            None => Err(format!("scene: '{name}' is relative but the host gave no usable fmuResourceLocation; use an absolute path")),
        }
    }

    /// After initialisation the Real/Boolean parameters report the effective values (scene file,
    /// preset applied).
    fn write_back_parameters(&mut self) {
        let Some(scene) = &self.scene else { return };
        for (i, v) in VARIABLES.iter().enumerate() {
            match v.link {
                SceneLink::Real(_, get, _) => self.values[i] = Value::Real(get(scene)),
                SceneLink::Boolean(_, get, _) => self.values[i] = Value::Boolean(get(scene)),
                _ => {}
            }
        }
    }

    /// Refresh the requested outputs from the solver. Outputs are evaluated lazily, on
    /// fmi2GetReal, and only the groups asked for: forces are cheap, the D14 probes scan the
    /// particles, so a host reading only Fx pays nothing for the wave heights.
    fn update_outputs(&mut self, idx: &[usize]) {
        let Some(s) = &self.solver else { return };
        let wants = |names: &[&str]| idx.iter().any(|&i| names.contains(&VARIABLES[i].name));
        let mut vals: Vec<(&str, f64)> = Vec::new();
        if self.outputs_dirty[0] && wants(&["Fx", "Fz"]) {
            let f = s.force();
            vals.extend([("Fx", f.fx), ("Fz", f.fz)]);
            self.outputs_dirty[0] = false;
        }
        let want_eta = wants(&["eta_left", "eta_center", "eta_right"]);
        self.probes_read |= want_eta;
        let eta = (self.outputs_dirty[1] && want_eta).then(|| s.probe_elevations());
        if self.outputs_dirty[2] && wants(&["fluid_inside"]) {
            vals.push(("fluid_inside", s.fluid_inside()));
            self.outputs_dirty[2] = false;
        }
        for (n, x) in vals {
            self.values[vars::vr_of(n) as usize] = Value::Real(x);
        }
        if let Some(eta) = eta {
            self.set_eta(&eta);
        }
    }

    /// Store the wave heights of the current state (probes 1–3, D14).
    fn set_eta(&mut self, eta: &[f64]) {
        let names = ["eta_left", "eta_center", "eta_right"];
        for (k, n) in names.into_iter().enumerate() {
            let x = eta.get(k).copied().unwrap_or(0.0);
            self.values[vars::vr_of(n) as usize] = Value::Real(x);
        }
        self.outputs_dirty[1] = false;
    }

    fn var(&self, vr: Fmi2ValueReference, kind: Kind) -> Result<usize, String> {
        let i = vr as usize;
        match VARIABLES.get(i) {
            Some(v) if v.kind == kind => Ok(i),
            Some(v) => Err(format!(
                "value reference {vr} is {} of type {:?}, not {kind:?}",
                v.name, v.kind
            )),
            None => Err(format!("no {kind:?} variable with value reference {vr}")),
        }
    }

    const GET_MODES: [Mode; 5] = [
        Mode::Initialization,
        Mode::StepComplete,
        Mode::StepFailed,
        Mode::Terminated,
        Mode::Error,
    ];

    /// fmi2GetReal.
    pub fn get_real(&mut self, vrs: &[Fmi2ValueReference], out: &mut [f64]) -> Result<(), String> {
        self.require("fmi2GetReal", &Self::GET_MODES)?;
        let idx: Vec<usize> = vrs
            .iter()
            .map(|&vr| self.var(vr, Kind::Real))
            .collect::<Result<_, _>>()?;
        if idx
            .iter()
            .any(|&i| VARIABLES[i].causality == Causality::Output)
        {
            if self.mode == Mode::Initialization {
                self.ensure_solver()?;
            }
            self.update_outputs(&idx);
        }
        for (o, i) in out.iter_mut().zip(idx) {
            *o = match self.values[i] {
                Value::Real(x) => x,
                _ => f64::NAN,
            };
        }
        Ok(())
    }

    /// fmi2GetBoolean.
    pub fn get_boolean(
        &mut self,
        vrs: &[Fmi2ValueReference],
        out: &mut [bool],
    ) -> Result<(), String> {
        self.require("fmi2GetBoolean", &Self::GET_MODES)?;
        for (o, &vr) in out.iter_mut().zip(vrs) {
            let i = self.var(vr, Kind::Boolean)?;
            *o = matches!(self.values[i], Value::Boolean(true));
        }
        Ok(())
    }

    /// fmi2GetString: pointers stay valid until the next fmi2GetString on this instance.
    pub fn get_string(&mut self, vrs: &[Fmi2ValueReference]) -> Result<&[CString], String> {
        self.require("fmi2GetString", &Self::GET_MODES)?;
        let mut strings = Vec::with_capacity(vrs.len());
        for &vr in vrs {
            let i = self.var(vr, Kind::String)?;
            let s = match &self.values[i] {
                Value::String(s) => s.as_str(),
                _ => "",
            };
            strings.push(CString::new(s.replace('\0', "?")).unwrap_or_default());
        }
        self.strings = strings;
        Ok(&self.strings)
    }

    fn check_settable(&self, func: &str, i: usize) -> Result<(), String> {
        let v = &VARIABLES[i];
        match v.causality {
            Causality::Output => Err(format!("{} is an output and cannot be set", v.name)),
            Causality::Input => self.require(
                func,
                &[Mode::Instantiated, Mode::Initialization, Mode::StepComplete],
            ),
            Causality::Parameter => {
                if matches!(self.mode, Mode::Instantiated | Mode::Initialization) {
                    Ok(())
                } else {
                    Err(format!("parameter {} is fixed: set it before fmi2ExitInitializationMode (mode is {:?})", v.name, self.mode))
                }
            }
        }
    }

    fn store(&mut self, i: usize, value: Value) {
        if VARIABLES[i].causality == Causality::Parameter && self.values[i] != value {
            // A parameter change invalidates a solver built for output queries in initialization mode.
            self.solver = None;
            self.scene = None;
        }
        self.values[i] = value;
        self.set_by_host[i] = true;
    }

    /// fmi2SetReal: NaN or infinite values are rejected, naming the variable.
    pub fn set_real(&mut self, vrs: &[Fmi2ValueReference], vals: &[f64]) -> Result<(), String> {
        let mut checked = Vec::with_capacity(vrs.len());
        for (&vr, &x) in vrs.iter().zip(vals) {
            let i = self.var(vr, Kind::Real)?;
            self.check_settable("fmi2SetReal", i)?;
            if !x.is_finite() {
                return Err(format!(
                    "{} = {x} is not a finite number",
                    VARIABLES[i].name
                ));
            }
            checked.push((i, x));
        }
        for (i, x) in checked {
            self.store(i, Value::Real(x));
        }
        Ok(())
    }

    /// fmi2SetBoolean.
    pub fn set_boolean(&mut self, vrs: &[Fmi2ValueReference], vals: &[bool]) -> Result<(), String> {
        for (&vr, &b) in vrs.iter().zip(vals) {
            let i = self.var(vr, Kind::Boolean)?;
            self.check_settable("fmi2SetBoolean", i)?;
            self.store(i, Value::Boolean(b));
        }
        Ok(())
    }

    /// fmi2SetString.
    pub fn set_string(
        &mut self,
        vrs: &[Fmi2ValueReference],
        vals: &[String],
    ) -> Result<(), String> {
        for (&vr, s) in vrs.iter().zip(vals) {
            let i = self.var(vr, Kind::String)?;
            self.check_settable("fmi2SetString", i)?;
            self.store(i, Value::String(s.clone()));
        }
        Ok(())
    }

    /// Check that a value reference list only names variables of the given type (fmi2Get/SetInteger).
    pub fn no_integers(&self, vrs: &[Fmi2ValueReference]) -> Result<(), String> {
        match vrs.first() {
            None => Ok(()),
            Some(&vr) => self.var(vr, Kind::Real).and(Err(format!(
                "this FMU has no Integer variables (value reference {vr})"
            ))),
        }
    }

    fn input(&self, name: &str) -> f64 {
        match self.values[vars::vr_of(name) as usize] {
            Value::Real(x) => x,
            _ => f64::NAN,
        }
    }

    /// fmi2DoStep: checks the communication point, the step size, the inputs and the cost, then
    /// advances the solver on its own grid of internal steps dt (`Solver::advance`, docs/fmu.md
    /// "Communication step size"): the outputs change only when an internal step completes.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        self.require("fmi2DoStep", &[Mode::StepComplete])?;
        if !(h.is_finite() && h > 0.0) {
            return Err(format!(
                "communicationStepSize must be finite and > 0, got {h}"
            ));
        }
        let tol = 1e-9 * (1.0 + self.time.abs().max(h));
        if !(t.is_finite() && (t - self.time).abs() <= tol) {
            return Err(format!(
                "currentCommunicationPoint = {t} s does not continue from the FMU time {} s",
                self.time
            ));
        }
        if let Some(stop) = self.stop_time {
            if t + h > stop + tol {
                return Err(format!(
                    "step to {} s passes the stopTime {stop} s set in fmi2SetupExperiment",
                    t + h
                ));
            }
        }
        let (ax, az) = (self.input("ax"), self.input("az"));
        for (n, x) in [("ax", ax), ("az", az)] {
            if !x.is_finite() {
                return Err(format!("input {n} = {x} is not finite"));
            }
        }
        let solver = self.solver.as_mut().ok_or("no solver (internal error)")?;
        let (steps, bound) = (solver.steps_for(h), max_steps_per_do_step(solver.n_fluid()));
        if steps > bound {
            return Err(format!(
                "communicationStepSize = {h} s needs {steps} internal steps of dt = {} s ({:.3e} particle-steps for {} fluid particles); one doStep may take at most {bound} internal steps ({MAX_PARTICLE_STEPS_PER_DO_STEP} particle-steps), i.e. communicationStepSize <= {:.4e} s: use shorter communication steps or a larger dt",
                solver.dt(),
                steps as f64 * solver.n_fluid() as f64,
                solver.n_fluid(),
                bound as f64 * solver.dt()
            ));
        }
        // The whole doStep runs inside the calling thread's pool, on the calling thread itself
        // (`crate::pool`), so the ~10 parallel loops of every SPH step fork from the host's thread
        // with no hand-over to a pool thread and back (DESIGN §6).
        let probes = self.probes_read;
        let stepped: Result<(u64, Option<Vec<f64>>), StepError> = crate::pool::run(|| {
            let completed = solver.advance(h, BaseAccel { ax, az })?;
            // the same values the host would get at its read, computed here in parallel
            Ok((
                completed,
                (probes && completed > 0).then(|| solver.probe_elevations_par()),
            ))
        });
        match stepped {
            Ok((completed, eta)) => {
                if let Some(note) = self.solver.as_mut().and_then(Solver::take_thread_note) {
                    self.event(&note);
                }
                self.time = t + h;
                // a doStep ending inside the pending internal step leaves the outputs as they were
                if completed > 0 {
                    self.outputs_dirty = [true; 3];
                    self.probes_read = false;
                    if let Some(eta) = eta {
                        self.set_eta(&eta);
                    }
                }
                Ok(())
            }
            Err(e) => {
                self.outputs_dirty = [true; 3];
                self.mode = Mode::StepFailed;
                Err(format!("step from t = {t} s by {h} s failed ({e}); the instance needs fmi2Reset (or fmi2SetFMUstate)"))
            }
        }
    }

    /// Communication time of the last successful step (fmi2GetRealStatus(fmi2LastSuccessfulTime)).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// fmi2Terminate.
    pub fn terminate(&mut self) -> Result<(), String> {
        self.require("fmi2Terminate", &[Mode::StepComplete, Mode::StepFailed])?;
        self.mode = Mode::Terminated;
        self.event("terminated");
        Ok(())
    }

    /// fmi2Reset: back to the state after fmi2Instantiate (start values, no solver).
    pub fn reset(&mut self) -> Result<(), String> {
        self.require("fmi2Reset", NOT_FATAL)?;
        self.reset_values();
        self.event("reset to the instantiated mode with start values");
        Ok(())
    }

    /// fmi2GetFMUstate.
    pub fn get_state(&mut self) -> Result<SavedState, String> {
        self.require(
            "fmi2GetFMUstate",
            &[Mode::StepComplete, Mode::StepFailed, Mode::Terminated],
        )?;
        let solver = self.solver.as_ref().ok_or("no solver (internal error)")?;
        let inputs = VARIABLES
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == Causality::Input)
            .map(|(i, _)| match self.values[i] {
                Value::Real(x) => x,
                _ => 0.0,
            });
        Ok(SavedState {
            mode: self.mode,
            time: self.time,
            inputs: inputs.collect(),
            scene_hash: self.scene_hash,
            solver: solver.try_state().map_err(|e| e.to_string())?,
        })
    }

    /// fmi2SetFMUstate. In the instantiated or initialization mode the solver is first built
    /// from the current parameters, so a deserialized state restores into a fresh instance;
    /// the parameters must describe the same scene as the saved one.
    pub fn set_state(&mut self, st: &SavedState) -> Result<(), String> {
        self.require(
            "fmi2SetFMUstate",
            &[
                Mode::Instantiated,
                Mode::Initialization,
                Mode::StepComplete,
                Mode::StepFailed,
                Mode::Terminated,
            ],
        )?;
        st.validate()?;
        self.ensure_solver()?;
        if st.scene_hash != self.scene_hash {
            return Err(
                "the saved state belongs to different parameters (scene) than this instance's"
                    .into(),
            );
        }
        let solver = self.solver.as_mut().ok_or("no solver (internal error)")?;
        crate::pool::run(|| solver.set_state(&st.solver))?;
        let mut k = 0;
        for (i, v) in VARIABLES.iter().enumerate() {
            if v.causality == Causality::Input {
                self.values[i] = Value::Real(st.inputs.get(k).copied().unwrap_or(0.0));
                k += 1;
            }
        }
        self.write_back_parameters();
        self.time = st.time;
        self.mode = st.mode;
        self.outputs_dirty = [true; 3];
        self.event(&format!("state restored at t = {} s", st.time));
        Ok(())
    }
}

impl SavedState {
    /// The checks of a state before it is used (on deserialize and on fmi2SetFMUstate): one
    /// finite value per input, a finite time, and the solver state's own checks
    /// ([`SolverState::check`]: sizes, finite values, positions inside the simulated domain).
    pub fn validate(&self) -> Result<(), String> {
        let ni = input_count();
        if self.inputs.len() != ni {
            return Err(format!(
                "the state holds {} inputs, this FMU has {ni}",
                self.inputs.len()
            ));
        }
        if let Some(x) = self.inputs.iter().find(|x| !x.is_finite()) {
            return Err(format!("an input of the state is {x}"));
        }
        if !self.time.is_finite() {
            return Err(format!("the state's time {} is not finite", self.time));
        }
        self.solver
            .check()
            .map_err(|e| format!("the solver state: {e}"))
    }

    /// Size of the serialized state ([`SavedState::write_to`]).
    pub fn encoded_len(&self) -> usize {
        8 + 4
            + 8
            + 4
            + guid().len()
            + 8
            + 1
            + 8
            + 4
            + 8 * self.inputs.len()
            + 8
            + self.solver.encoded_len()
            + 8
    }

    /// Serialise (fmi2SerializeFMUstate) into `out` of exactly [`SavedState::encoded_len`]
    /// bytes, little-endian: magic "TLDFMUst", format version (u32), total size (u64), GUID
    /// (u32 length + bytes), scene hash (u64), mode (u8: 0 stepComplete, 1 step failed,
    /// 2 terminated), time (f64), inputs (u32 count + f64 each), the solver's own versioned
    /// bytes (u64 length + bytes), and last the [`checksum`] of all the bytes before it (u64).
    pub fn write_to(&self, out: &mut [u8]) {
        assert_eq!(out.len(), self.encoded_len(), "FMU state buffer size");
        let g = guid().as_bytes();
        let mut w = Writer { b: out, pos: 0 };
        w.put(STATE_MAGIC);
        w.put(&STATE_VERSION.to_le_bytes());
        w.put(&(w.b.len() as u64).to_le_bytes());
        w.put(&(g.len() as u32).to_le_bytes());
        w.put(g);
        w.put(&self.scene_hash.to_le_bytes());
        w.put(&[match self.mode {
            Mode::StepFailed => 1,
            Mode::Terminated => 2,
            _ => 0,
        }]);
        w.put(&self.time.to_le_bytes());
        w.put(&(self.inputs.len() as u32).to_le_bytes());
        for x in &self.inputs {
            w.put(&x.to_le_bytes());
        }
        let sl = self.solver.encoded_len();
        w.put(&(sl as u64).to_le_bytes());
        self.solver.write_to(&mut w.b[w.pos..w.pos + sl]);
        w.pos += sl;
        let sum = checksum(&w.b[..w.pos]);
        w.put(&sum.to_le_bytes());
        debug_assert_eq!(w.pos, w.b.len());
    }

    /// Serialise ([`SavedState::write_to`]) into a new vector.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = vec![0; self.encoded_len()];
        self.write_to(&mut out);
        out
    }

    /// Parse bytes of [`SavedState::write_to`]: magic, version, size and checksum first (any
    /// corrupted byte is refused here), then the GUID, the mode, and [`SavedState::validate`].
    pub fn from_bytes(b: &[u8]) -> Result<SavedState, String> {
        let mut r = Reader { b, pos: 0 };
        if r.take(8)? != STATE_MAGIC {
            return Err("not a TunedLiquidDamper FMU state (bad magic)".into());
        }
        let version = r.u32()?;
        if version != STATE_VERSION {
            return Err(format!(
                "FMU state format version {version}, this FMU reads version {STATE_VERSION}"
            ));
        }
        let total = r.u64()?;
        if total != b.len() as u64 {
            return Err(format!(
                "FMU state is {} bytes, its header says {total}",
                b.len()
            ));
        }
        let (body, sum) = b.split_at(b.len().checked_sub(8).ok_or("FMU state truncated")?);
        if checksum(body).to_le_bytes() != sum {
            return Err(
                "FMU state checksum mismatch: the bytes were corrupted after serialization".into(),
            );
        }
        let mut r = Reader {
            b: body,
            pos: r.pos,
        };
        let gl = r.u32()? as usize;
        let g = r.take(gl)?;
        if g != guid().as_bytes() {
            return Err(format!(
                "FMU state was saved by a different FMU build (GUID {}, this FMU {})",
                String::from_utf8_lossy(g),
                guid()
            ));
        }
        let scene_hash = r.u64()?;
        let mode = match r.take(1)?[0] {
            0 => Mode::StepComplete,
            1 => Mode::StepFailed,
            2 => Mode::Terminated,
            m => return Err(format!("FMU state mode {m} is not 0, 1 or 2")),
        };
        let time = r.f64()?;
        let ni = r.u32()? as usize;
        if ni != input_count() {
            return Err(format!(
                "the state holds {ni} inputs, this FMU has {}",
                input_count()
            ));
        }
        let inputs = (0..ni)
            .map(|_| r.f64())
            .collect::<Result<Vec<f64>, String>>()?;
        let sl = usize::try_from(r.u64()?).map_err(|_| "FMU state truncated")?;
        let solver =
            SolverState::from_bytes(r.take(sl)?).map_err(|e| format!("the solver state: {e}"))?;
        if r.pos != body.len() {
            return Err("trailing bytes after the FMU state".into());
        }
        let st = SavedState {
            mode,
            time,
            inputs,
            scene_hash,
            solver,
        };
        st.validate()?;
        Ok(st)
    }
}

/// Number of input variables (ax, az).
fn input_count() -> usize {
    VARIABLES
        .iter()
        .filter(|v| v.causality == Causality::Input)
        .count()
}

struct Writer<'a> {
    b: &'a mut [u8],
    pos: usize,
}

impl Writer<'_> {
    fn put(&mut self, bytes: &[u8]) {
        self.b[self.pos..self.pos + bytes.len()].copy_from_slice(bytes);
        self.pos += bytes.len();
    }
}

struct Reader<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.b.len())
            .ok_or("FMU state truncated")?;
        let s = &self.b[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.take(8)?.try_into().unwrap()))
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

fn problem_lines(p: &[tld_solver::SceneProblem]) -> Vec<String> {
    p.iter()
        .map(|p| match vars::var_for_scene_field(&p.field) {
            Some(v) => format!("{v} ({}): {}", p.field, p.reason),
            None => format!("scene {}: {}", p.field, p.reason),
        })
        .collect()
}

fn describe_problems(p: &[tld_solver::SceneProblem]) -> String {
    format!(
        "invalid parameters ({} problem{}):\n  {}",
        p.len(),
        if p.len() == 1 { "" } else { "s" },
        problem_lines(p).join("\n  ")
    )
}

/// Read a C string argument (NULL → None, invalid UTF-8 → error).
///
/// # Safety
/// `p` must be NULL or point to a NUL-terminated string.
pub unsafe fn c_str<'a>(p: Fmi2String) -> Result<Option<&'a str>, String> {
    if p.is_null() {
        return Ok(None);
    }
    // SAFETY: caller guarantees a NUL-terminated string.
    unsafe { CStr::from_ptr(p) }
        .to_str()
        .map(Some)
        .map_err(|_| "string argument is not valid UTF-8".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resource_uris() {
        assert_eq!(
            resource_dir_from_uri("file:///tmp/a%20b/resources").unwrap(),
            PathBuf::from("/tmp/a b/resources")
        );
        assert_eq!(
            resource_dir_from_uri("file:/tmp/x").unwrap(),
            PathBuf::from("/tmp/x")
        );
        assert_eq!(
            resource_dir_from_uri("file://localhost/tmp/x/").unwrap(),
            PathBuf::from("/tmp/x/")
        );
        assert_eq!(
            resource_dir_from_uri("/tmp/x").unwrap(),
            PathBuf::from("/tmp/x")
        );
        assert!(resource_dir_from_uri("http://example.com/x").is_err());
        assert!(resource_dir_from_uri("file://server/share").is_err());
        assert!(resource_dir_from_uri("file:///tmp/%zz").is_err());
        assert!(resource_dir_from_uri("file:relative").is_err());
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
        let mut i = Instance::new("t", None, None, false);
        i.set_string(&[vars::vr_of("screens")], &["0.4,0.4".into()])
            .unwrap();
        let e = i.resolve_scene().unwrap_err();
        assert!(
            e.contains("screens (screens[1].x)") && e.contains("double the loss"),
            "{e}"
        );
        i.set_string(&[vars::vr_of("screens")], &["0.4,,0.6".into()])
            .unwrap();
        assert!(i.resolve_scene().unwrap_err().contains("empty"));
    }

    #[test]
    fn invalid_parameters_are_all_listed_by_variable() {
        let mut i = Instance::new("t", None, None, false);
        i.set_real(&[vars::vr_of("dp"), vars::vr_of("h")], &[-1.0, 0.5])
            .unwrap();
        i.set_boolean(&[vars::vr_of("ceiling")], &[true]).unwrap();
        i.set_string(&[vars::vr_of("screens")], &["0.4,1.3".into()])
            .unwrap();
        let e = i.resolve_scene().unwrap_err();
        for needle in [
            "dp (numerics.dp)",
            "h (tank.depth)",
            "screens (screens[1].x)",
        ] {
            assert!(e.contains(needle), "{needle} missing in {e}");
        }
    }

    #[test]
    fn defaults_are_t3_with_screens() {
        let i = Instance::new("t", None, None, false);
        let s = i.resolve_scene().unwrap();
        assert_eq!(s, Scene::t3_with_screens().resolved().unwrap());
    }

    #[test]
    fn host_scalars_override_scene_file_and_preset_overrides_dp() {
        let dir = std::env::temp_dir().join(format!("tld-fmu-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut base = Scene::default();
        base.tank.length = 1.2;
        base.tank.depth = 0.1;
        base.screens = vec![Screen {
            x: 0.5,
            cl: 3.0,
            ..Screen::default()
        }];
        std::fs::write(dir.join("s.toml"), base.to_toml()).unwrap();
        let uri = format!("file://{}", dir.display());
        let mut i = Instance::new("t", Some(&uri), None, false);
        i.set_string(
            &[vars::vr_of("scene"), vars::vr_of("preset")],
            &["s.toml".into(), "draft".into()],
        )
        .unwrap();
        i.set_real(&[vars::vr_of("h")], &[0.12]).unwrap();
        let s = i.resolve_scene().unwrap();
        assert_eq!(s.tank.length, 1.2); // from the file
        assert_eq!(s.tank.depth, 0.12); // host override
        assert_eq!(s.screens.len(), 1); // the file's screens, Cl not set by the host
        assert_eq!(s.screens[0].cl, 3.0);
        assert_eq!(s.numerics.dp, 0.010); // preset draft
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn state_bytes_roundtrip_and_checks() {
        let mut i = Instance::new("t", None, None, false);
        i.set_real(&[vars::vr_of("dp")], &[0.014]).unwrap();
        i.enter_initialization().unwrap();
        i.exit_initialization().unwrap();
        i.set_real(&[vars::vr_of("ax")], &[0.3]).unwrap();
        i.do_step(0.0, 0.01).unwrap();
        let st = i.get_state().unwrap();
        let b = st.to_bytes();
        let back = SavedState::from_bytes(&b).unwrap();
        assert_eq!(back.to_bytes(), b);
        assert!(SavedState::from_bytes(&b[..b.len() - 1]).is_err());
        let mut bad = b.clone();
        bad[0] = b'X';
        assert!(SavedState::from_bytes(&bad).is_err());
        let mut bad = b.clone();
        bad[24] ^= 1; // inside the GUID
        assert!(SavedState::from_bytes(&bad)
            .unwrap_err()
            .contains("checksum"));
        reseal(&mut bad);
        assert!(SavedState::from_bytes(&bad).unwrap_err().contains("GUID"));
    }

    /// Recompute the checksum of a serialized state (its last 8 bytes).
    fn reseal(b: &mut [u8]) {
        let n = b.len() - 8;
        let sum = checksum(&b[..n]);
        b[n..].copy_from_slice(&sum.to_le_bytes());
    }

    /// States whose checksum is right but whose content is not are refused, naming the problem:
    /// NaN time or input, an unknown mode, a particle outside the tank.
    #[test]
    fn sealed_states_with_bad_content_are_refused() {
        let mut i = Instance::new("t", None, None, false);
        i.set_real(&[vars::vr_of("dp")], &[0.014]).unwrap();
        i.enter_initialization().unwrap();
        i.exit_initialization().unwrap();
        i.do_step(0.0, 0.01).unwrap();
        let b = i.get_state().unwrap().to_bytes();
        let g = guid().len();
        // offsets: magic 8, version 4, size 8, GUID length 4 + GUID, scene hash 8, mode 1,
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
            let e = match SavedState::from_bytes(&bad) {
                Err(e) => e,
                // the scene hash is checked against the instance on fmi2SetFMUstate
                Ok(st) => i.set_state(&st).unwrap_err(),
            };
            assert!(e.contains(needle), "{needle}: {e}");
        }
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
        let mut i = Instance::new("t", None, None, false);
        i.set_string(
            &[vars::vr_of("scene")],
            &["[tank]\nlength = 1.2\n[[screens]]\nx = 0.5\n".into()],
        )
        .unwrap();
        let s = i.resolve_scene().unwrap();
        assert_eq!(s.tank.length, 1.2);
        assert_eq!(s.screens.len(), 1);
        i.set_string(&[vars::vr_of("scene")], &["[tank]\nlenght = 1.2".into()])
            .unwrap();
        let e = i.resolve_scene().unwrap_err();
        assert!(e.contains("TOML text") && e.contains("lenght"), "{e}");
    }

    /// The wave heights a host reads are the same bits whether they were evaluated inside the
    /// doStep (the host read them the step before) or at the read (it did not), with steps of
    /// dt and with steps that end inside an internal step (no new outputs).
    #[test]
    fn eta_read_every_step_equals_eta_read_once() {
        let eta = [
            vars::vr_of("eta_left"),
            vars::vr_of("eta_center"),
            vars::vr_of("eta_right"),
        ];
        let run = |read_every_step: bool, steps: &[f64]| {
            let mut i = Instance::new("t", None, None, false);
            i.set_real(&[vars::vr_of("dp"), vars::vr_of("dt")], &[0.014, 1e-3])
                .unwrap();
            i.enter_initialization().unwrap();
            i.exit_initialization().unwrap();
            let mut out = [0.0; 3];
            let mut t = 0.0f64;
            for k in 0..200 {
                let h = steps[k % steps.len()];
                let ax = 0.5 * (5.0 * t).sin();
                i.set_real(&[vars::vr_of("ax")], &[ax]).unwrap();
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

    #[test]
    fn wrong_order_and_bad_inputs() {
        let mut i = Instance::new("t", None, None, false);
        assert!(i.do_step(0.0, 0.01).is_err());
        assert!(i.exit_initialization().is_err());
        assert!(i
            .set_real(&[vars::vr_of("ax")], &[f64::NAN])
            .unwrap_err()
            .contains("ax"));
        assert!(i.set_real(&[vars::vr_of("Fx")], &[1.0]).is_err());
        i.set_real(&[vars::vr_of("dp")], &[0.014]).unwrap();
        i.enter_initialization().unwrap();
        i.exit_initialization().unwrap();
        assert!(i
            .set_real(&[vars::vr_of("dp")], &[0.01])
            .unwrap_err()
            .contains("fixed"));
        assert!(i.do_step(0.5, 0.01).unwrap_err().contains("continue"));
        assert!(i.do_step(0.0, 0.0).is_err());
        i.do_step(0.0, 0.01).unwrap();
        i.do_step(0.01, 0.003).unwrap();
        assert!((i.time() - 0.013).abs() < 1e-15);
    }
}
