//! The generic FMI 2.0 co-simulation shell: one instance's mode, values, experiment times,
//! logging, resources and FMU states around a [`Model`] that knows what the variables mean.
//!
//! The shell knows the variables only through the model's table ([`scalar::Var`]): it stores
//! their values ([`values::Values`]), dispatches fmi2Get*/fmi2Set* by typed value reference,
//! refuses what the FMI rules forbid ([`modes`]), checks the communication points of
//! fmi2DoStep, and saves and restores its own part of an FMU state ([`state_format`]). What a
//! parameter does, how a step is taken and what an output holds is the model's.
//!
//! There is no global mutable state: any number of instances run side by side (FMI 2.0
//! `canBeInstantiatedOnlyOncePerProcess="false"`). The methods are safe Rust returning
//! `Result<_, String>`; `exports.rs` checks the mode table first ([`Instance::permit`]) and turns
//! an `Err` into `fmi2Error` plus a log line under `logStatusError`.

pub mod logging;
pub mod modes;
pub mod resources;
pub mod scalar;
pub mod state_format;
pub mod values;

use crate::ffi::*;
use logging::Logger;
use modes::{Function, Mode};
use resources::Resources;
use scalar::{lookup, BooleanVr, Causality, Kind, RealVr, StringVr, Var};
use state_format::{Payload, SavedState};
use std::ffi::CString;
use tld_solver::num;
use values::Values;

/// Why a model's step did not complete.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum StepFailure {
    /// Refused before any work (e.g. beyond the model's bound of one step): the instance stays
    /// where it was.
    Refused(String),
    /// The step failed on the way: the model is back at the step's start (its outputs and its
    /// saved state are those of the communication point the step started from); the instance
    /// goes to stepFailed.
    Failed(String),
}

/// What the shell needs from a model.
pub trait Model: Sized {
    /// The model's data on each row of its variable table.
    type Link: 'static;
    /// The model's part of a saved FMU state.
    type State: Payload + Clone + std::fmt::Debug;

    /// The variable table in value-reference order.
    fn variables() -> &'static [Var<Self::Link>];

    /// Build the model from the parameter values (at fmi2ExitInitializationMode, or when an
    /// output is read in initialization mode); invalid parameters give one error listing every
    /// problem.
    fn build(values: &Values, log: &Logger, resources: &Resources) -> Result<Self, String>;

    /// The model's internal time step (s): the FMU time must resolve it, so
    /// fmi2ExitInitializationMode refuses a startTime or stopTime near which consecutive doubles
    /// are more than [`MAX_TIME_SPACING`] of it apart.
    fn time_step(&self) -> f64;

    /// Log what initialization built (once, at fmi2ExitInitializationMode, at `time`).
    fn report(&self, time: f64, log: &Logger);

    /// Store the effective values of the parameters (after the model resolved them: defaults,
    /// files, presets) so that the host reads them back.
    fn effective_parameters(&self, values: &mut Values);

    /// Bring the outputs among the variables at `requested` (table indices) up to date in
    /// `values`.
    fn update_outputs(&mut self, requested: &[usize], values: &mut Values);

    /// Advance from the communication point `t` by `h` with the inputs in `values` (the shell
    /// checked `t`, `h` and the inputs); the model may store outputs in `values` and log events
    /// of the step (e.g. a change of its thread choice) through `log`.
    fn do_step(
        &mut self,
        t: f64,
        h: f64,
        values: &mut Values,
        log: &Logger,
    ) -> Result<(), StepFailure>;

    /// A fingerprint of the parameters the model was built from: a saved state restores only
    /// into a model with the same.
    fn fingerprint(&self) -> u64;

    /// The model's state (fmi2GetFMUstate).
    fn save(&self) -> Result<Self::State, String>;

    /// Restore a saved state (checked by [`Payload::check`]).
    fn restore(&mut self, state: &Self::State) -> Result<(), String>;
}

/// The largest spacing of consecutive doubles near the experiment's times, as a fraction of the
/// model's time step ([`Model::time_step`]): beyond it a time near startTime cannot follow the
/// internal steps (at startTime = 1e308 s, t + h is t: the FMU time never advances).
pub const MAX_TIME_SPACING: f64 = 1e-3;

/// Communication points within this many spacings of doubles ([`spacing`]) of the FMU time, plus
/// [`STEP_TOLERANCE`] of the step, continue from it: they absorb the rounding of a host's
/// `t + h` sums and of its `t0 + k h` products, whatever the magnitude of t.
pub const TIME_ULPS: f64 = 8.0;

/// The part of a communication step by which a communication point may miss the FMU time
/// ([`TIME_ULPS`]).
pub const STEP_TOLERANCE: f64 = 1e-9;

/// The spacing of doubles at `t` (its unit in the last place; infinite beyond the largest).
pub fn spacing(t: f64) -> f64 {
    let a = t.abs();
    a.next_up() - a
}

/// How far a communication point may be from the FMU time `time` for a step of `h`
/// ([`TIME_ULPS`], [`STEP_TOLERANCE`]).
fn time_tolerance(time: f64, t: f64, h: f64) -> f64 {
    TIME_ULPS * spacing(time).max(spacing(t)) + STEP_TOLERANCE * h
}

/// Value of the cookie field of a live [`Instance`] (catches some stale or foreign pointers).
pub const COOKIE: u64 = 0x544c_445f_464d_5532; // "TLD_FMU2"

/// An FMU instance (the `fmi2Component` handed to the host is a `Box<Instance<M>>`).
pub struct Instance<M: Model> {
    cookie: u64,
    log: Logger,
    resources: Resources,
    mode: Mode,
    values: Values,
    start_time: f64,
    stop_time: Option<f64>,
    time: f64,
    model: Option<M>,
    strings: Vec<CString>,
    /// The variable indices of the last fmi2GetReal (kept, so that a read allocates nothing).
    requested: Vec<usize>,
}

/// The Real inputs of a table, with their references.
fn inputs<L>(vars: &[Var<L>]) -> impl Iterator<Item = (RealVr, &Var<L>)> {
    vars.iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Input && v.kind == Kind::Real)
        .map(|(i, v)| (RealVr(i as Fmi2ValueReference), v))
}

impl<M: Model> Instance<M> {
    /// Create an instance (fmi2Instantiate after the GUID and type checks).
    pub fn new(
        name: &str,
        resource_location: Option<&str>,
        callbacks: Option<Fmi2CallbackFunctions>,
        logging_on: bool,
    ) -> Instance<M> {
        let log = Logger::new(name, callbacks, logging_on);
        let resources = Resources::at(resource_location, &log);
        Instance {
            cookie: COOKIE,
            log,
            resources,
            mode: Mode::Instantiated,
            values: Values::start(M::variables()),
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
            model: None,
            strings: Vec::new(),
            requested: Vec::new(),
        }
    }

    /// Whether this looks like a live instance.
    pub fn is_live(&self) -> bool {
        self.cookie == COOKIE
    }

    /// Mark the instance dead (fmi2FreeInstance) before it is dropped.
    pub fn kill(&mut self) {
        self.cookie = 0;
    }

    /// The current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The host's logger.
    pub fn log(&self) -> &Logger {
        &self.log
    }

    /// The mode table's answer for `function` in the current mode ([`modes::check`]): a
    /// misuse is logged and gives fmi2Error (fmi2Fatal once the instance is fatal).
    pub fn permit(&self, function: Function) -> Result<(), Fmi2Status> {
        modes::check(function, self.mode).map_err(|m| {
            let msg = m.to_string();
            if m.mode == Mode::Fatal {
                self.log.fatal(function.name(), &msg)
            } else {
                self.log.error(function.name(), &msg)
            }
        })
    }

    /// An internal error (a panic caught at the C boundary) in `function`: the instance is
    /// fatal from now on; returns fmi2Fatal.
    pub fn fatal(&mut self, function: Function, msg: &str) -> Fmi2Status {
        self.mode = Mode::Fatal;
        self.log.fatal(function.name(), msg)
    }

    /// Log an error from `function` and return fmi2Error.
    pub fn error(&self, function: Function, msg: &str) -> Fmi2Status {
        self.log.error(function.name(), msg)
    }

    /// fmi2SetDebugLogging.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Result<(), String> {
        self.log.set_debug_logging(on, categories)
    }

    /// fmi2SetupExperiment.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), String> {
        if !start.is_finite() {
            return Err(format!("startTime must be finite, got {}", num(start)));
        }
        if let Some(s) = stop {
            if !(s.is_finite() && s >= start) {
                return Err(format!(
                    "stopTime {} must be finite and >= startTime {}",
                    num(s),
                    num(start)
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
        self.mode = Mode::Initialization;
        self.log.event("entered initialization mode");
        Ok(())
    }

    /// fmi2ExitInitializationMode: build the model from the parameters (every problem at once;
    /// invalid parameters, and experiment times the model's step cannot follow
    /// (`Instance::check_times`), leave the instance in the error mode), report the effective
    /// parameters, start at the experiment's start time.
    pub fn exit_initialization(&mut self) -> Result<(), String> {
        let checked = self
            .ensure_model()
            .map(|m| m.time_step())
            .and_then(|dt| self.check_times(dt));
        if let Err(e) = checked {
            self.mode = Mode::Error;
            return Err(e);
        }
        let model = self.model.as_ref().ok_or("no model (internal error)")?;
        model.effective_parameters(&mut self.values);
        self.time = self.start_time;
        self.mode = Mode::StepComplete;
        model.report(self.time, &self.log);
        Ok(())
    }

    /// The experiment's times resolve the model's time step `dt`: near startTime and stopTime
    /// consecutive doubles are at most [`MAX_TIME_SPACING`] dt apart.
    fn check_times(&self, dt: f64) -> Result<(), String> {
        let limit = MAX_TIME_SPACING * dt;
        for (name, t) in [
            ("startTime", Some(self.start_time)),
            ("stopTime", self.stop_time),
        ] {
            let Some(t) = t else { continue };
            if spacing(t) > limit {
                // the largest magnitude whose spacing is within the limit: 2^(e + 1) with
                // 2^(e - 52) <= limit
                let largest = 2f64.powi(limit.log2().floor() as i32 + 53);
                return Err(format!(
                    "{name} = {} s (fmi2SetupExperiment) is too large for the internal step dt = {} s: \
                     consecutive times near it are {} s apart, more than dt/{}, so the FMU time \
                     could not follow the internal steps; with this dt the experiment's times must \
                     stay below {} s",
                    num(t),
                    num(dt),
                    num(spacing(t)),
                    num(1.0 / MAX_TIME_SPACING),
                    num(largest)
                ));
            }
        }
        Ok(())
    }

    /// Build the model from the current parameters unless it exists.
    fn ensure_model(&mut self) -> Result<&mut M, String> {
        if self.model.is_none() {
            self.model = Some(M::build(&self.values, &self.log, &self.resources)?);
        }
        self.model
            .as_mut()
            .ok_or_else(|| "no model (internal error)".to_string())
    }

    /// fmi2GetReal: outputs are brought up to date by the model first (in initialization mode
    /// the model is built for that).
    pub fn get_real(&mut self, vrs: &[Fmi2ValueReference], out: &mut [f64]) -> Result<(), String> {
        let vars = M::variables();
        self.requested.clear();
        for &vr in vrs {
            let r: RealVr = lookup(vars, vr)?;
            self.requested.push(r.0 as usize);
        }
        if (self.requested.iter()).any(|&i| vars[i].causality == Causality::Output) {
            if self.mode == Mode::Initialization {
                self.ensure_model()?;
            }
            if let Some(model) = &mut self.model {
                model.update_outputs(&self.requested, &mut self.values);
            }
        }
        for (o, &i) in out.iter_mut().zip(&self.requested) {
            *o = self.values.real(RealVr(i as Fmi2ValueReference));
        }
        Ok(())
    }

    /// fmi2GetBoolean.
    pub fn get_boolean(
        &mut self,
        vrs: &[Fmi2ValueReference],
        out: &mut [bool],
    ) -> Result<(), String> {
        for (o, &vr) in out.iter_mut().zip(vrs) {
            *o = self
                .values
                .boolean(lookup::<BooleanVr, _>(M::variables(), vr)?);
        }
        Ok(())
    }

    /// fmi2GetString: pointers stay valid until the next fmi2GetString on this instance.
    pub fn get_string(&mut self, vrs: &[Fmi2ValueReference]) -> Result<&[CString], String> {
        let mut strings = Vec::with_capacity(vrs.len());
        for &vr in vrs {
            let s = self
                .values
                .string(lookup::<StringVr, _>(M::variables(), vr)?);
            strings.push(CString::new(s.replace('\0', "?")).unwrap_or_default());
        }
        self.strings = strings;
        Ok(&self.strings)
    }

    /// The variable at `index`, if the setters may change it in the current mode.
    fn settable(&self, index: usize) -> Result<&'static Var<M::Link>, String> {
        let v = &M::variables()[index];
        modes::settable(v.name, v.causality, self.mode)?;
        Ok(v)
    }

    /// After a host setting of the variable at `index`: a changed parameter invalidates a model
    /// built for output queries in initialization mode.
    fn host_changed(&mut self, index: usize, changed: bool) {
        if changed && M::variables()[index].causality == Causality::Parameter {
            self.model = None;
        }
    }

    /// fmi2SetReal: NaN or infinite values are rejected, naming the variable; nothing is set
    /// unless every value is accepted.
    pub fn set_real(&mut self, vrs: &[Fmi2ValueReference], vals: &[f64]) -> Result<(), String> {
        // every value checked before any is set: a refused call changes nothing
        for (&vr, &x) in vrs.iter().zip(vals) {
            let r: RealVr = lookup(M::variables(), vr)?;
            let v = self.settable(r.0 as usize)?;
            if !x.is_finite() {
                return Err(format!("{} = {} is not a finite number", v.name, num(x)));
            }
        }
        for (&vr, &x) in vrs.iter().zip(vals) {
            let r: RealVr = lookup(M::variables(), vr)?;
            let changed = self.values.host_real(r, x);
            self.host_changed(r.0 as usize, changed);
        }
        Ok(())
    }

    /// fmi2SetBoolean.
    pub fn set_boolean(&mut self, vrs: &[Fmi2ValueReference], vals: &[bool]) -> Result<(), String> {
        for (&vr, &b) in vrs.iter().zip(vals) {
            let r: BooleanVr = lookup(M::variables(), vr)?;
            self.settable(r.0 as usize)?;
            let changed = self.values.host_boolean(r, b);
            self.host_changed(r.0 as usize, changed);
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
            let r: StringVr = lookup(M::variables(), vr)?;
            self.settable(r.0 as usize)?;
            let changed = self.values.host_string(r, s);
            self.host_changed(r.0 as usize, changed);
        }
        Ok(())
    }

    /// fmi2GetInteger and fmi2SetInteger: there are no Integer variables; the error names the
    /// first value reference.
    pub fn no_integers(&self, vrs: &[Fmi2ValueReference]) -> Result<(), String> {
        match vrs.first() {
            None => Ok(()),
            Some(&vr) => lookup::<RealVr, _>(M::variables(), vr).and(Err(format!(
                "this FMU has no Integer variables (value reference {vr})"
            ))),
        }
    }

    /// fmi2DoStep: checks the communication point, the step size and the inputs, then lets the
    /// model advance; a failed step leaves the instance in stepFailed.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        if !(h.is_finite() && h > 0.0) {
            return Err(format!(
                "communicationStepSize must be finite and > 0, got {}",
                num(h)
            ));
        }
        let tol = time_tolerance(self.time, t, h);
        if !(t.is_finite() && (t - self.time).abs() <= tol) {
            return Err(format!(
                "currentCommunicationPoint = {} s does not continue from the FMU time {} s",
                num(t),
                num(self.time)
            ));
        }
        if let Some(stop) = self.stop_time {
            if t + h > stop + tol {
                return Err(format!(
                    "step to {} s passes the stopTime {} s set in fmi2SetupExperiment",
                    num(t + h),
                    num(stop)
                ));
            }
        }
        for (r, v) in inputs(M::variables()) {
            let x = self.values.real(r);
            if !x.is_finite() {
                return Err(format!("input {} = {} is not finite", v.name, num(x)));
            }
        }
        let model = self.model.as_mut().ok_or("no model (internal error)")?;
        match model.do_step(t, h, &mut self.values, &self.log) {
            Ok(()) => {
                self.time = t + h;
                Ok(())
            }
            Err(StepFailure::Refused(e)) => Err(e),
            Err(StepFailure::Failed(e)) => {
                self.mode = Mode::StepFailed;
                Err(format!("step from t = {} s by {} s failed ({e}); the instance needs fmi2Reset (or fmi2SetFMUstate)", num(t), num(h)))
            }
        }
    }

    /// Communication time of the last successful step (fmi2GetRealStatus(fmi2LastSuccessfulTime)).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// fmi2Terminate.
    pub fn terminate(&mut self) -> Result<(), String> {
        self.mode = Mode::Terminated;
        self.log.event("terminated");
        Ok(())
    }

    /// fmi2Reset: back to the state after fmi2Instantiate (start values, no model).
    pub fn reset(&mut self) -> Result<(), String> {
        self.values = Values::start(M::variables());
        self.model = None;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.mode = Mode::Instantiated;
        self.log
            .event("reset to the instantiated mode with start values");
        Ok(())
    }

    /// Number of Real inputs (the inputs an FMU state holds).
    fn input_count() -> usize {
        inputs(M::variables()).count()
    }

    /// fmi2GetFMUstate. After a failed step the model is at fmi2LastSuccessfulTime
    /// ([`StepFailure::Failed`]): the state is that of the last successful step, saved as
    /// stepComplete, so that restoring it continues from there.
    pub fn get_state(&mut self) -> Result<SavedState<M::State>, String> {
        let model = self.model.as_ref().ok_or("no model (internal error)")?;
        let mode = match self.mode {
            Mode::StepFailed => Mode::StepComplete,
            m => m,
        };
        Ok(SavedState {
            mode,
            time: self.time,
            inputs: inputs(M::variables())
                .map(|(r, _)| self.values.real(r))
                .collect(),
            fingerprint: model.fingerprint(),
            payload: model.save()?,
        })
    }

    /// fmi2SetFMUstate. In the instantiated or initialization mode the model is first built
    /// from the current parameters, so a deserialized state restores into a fresh instance;
    /// the parameters must be those of the saved state (same fingerprint).
    pub fn set_state(&mut self, st: &SavedState<M::State>) -> Result<(), String> {
        st.validate(Self::input_count())?;
        let model = self.ensure_model()?;
        if st.fingerprint != model.fingerprint() {
            return Err(
                "the saved state belongs to different parameters than this instance's".into(),
            );
        }
        model.restore(&st.payload)?;
        for ((r, _), &x) in inputs(M::variables()).zip(&st.inputs) {
            self.values.put_real(r, x);
        }
        if let Some(model) = &self.model {
            model.effective_parameters(&mut self.values);
        }
        self.time = st.time;
        self.mode = st.mode;
        self.log
            .event(&format!("state restored at t = {} s", num(st.time)));
        Ok(())
    }

    /// Parse a serialized state (fmi2DeSerializeFMUstate) of this FMU: see
    /// [`SavedState::from_bytes`].
    pub fn state_from_bytes(b: &[u8]) -> Result<SavedState<M::State>, String> {
        SavedState::from_bytes(b, Self::input_count())
    }
}
