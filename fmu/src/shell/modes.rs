//! The FMI 2.0 co-simulation state machine (spec §4.2.4): the modes of an instance and the one
//! table of the modes each function may be called in.
//!
//! Every entry point that takes an `fmi2Component` names its [`Function`]; before anything else
//! it asks [`check`] whether that function is allowed in the instance's current mode, and a
//! misuse is answered with `fmi2Error` and a log line (`fmi2Fatal` once the instance is fatal)
//! without touching the instance. `fmi2GetTypesPlatform`, `fmi2GetVersion` and
//! `fmi2Instantiate` take no instance and are not in the table.
//!
//! The table follows the spec's table of §4.2.4 with these differences:
//! * `stepInProgress` and `stepCanceled` do not exist: fmi2DoStep is synchronous (it never
//!   returns fmi2Pending), so fmi2CancelStep is allowed in no mode;
//! * fmi2GetFMUstate needs a model, so it is allowed in stepComplete, stepFailed and terminated
//!   only (not in instantiated, initializationMode or error);
//! * fmi2FreeInstance is also allowed in `Fatal`, so that a host can release the memory.
//!
//! Which variables a setter may change in a mode (the spec's footnotes) is [`settable`].

use super::scalar::Causality;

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

impl Mode {
    /// Every mode.
    pub const ALL: [Mode; 7] = [
        Mode::Instantiated,
        Mode::Initialization,
        Mode::StepComplete,
        Mode::StepFailed,
        Mode::Terminated,
        Mode::Error,
        Mode::Fatal,
    ];
}

/// A set of modes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Modes(u8);

impl Modes {
    /// The set of `modes`.
    pub const fn of(modes: &[Mode]) -> Modes {
        let mut bits = 0;
        let mut k = 0;
        while k < modes.len() {
            bits |= 1 << modes[k] as u8;
            k += 1;
        }
        Modes(bits)
    }

    /// Whether `mode` is in the set.
    pub const fn contains(self, mode: Mode) -> bool {
        self.0 & (1 << mode as u8) != 0
    }

    /// The modes of the set, in the order of [`Mode::ALL`].
    pub fn iter(self) -> impl Iterator<Item = Mode> {
        Mode::ALL.into_iter().filter(move |&m| self.contains(m))
    }
}

use Mode::{Error, Fatal, Initialization, Instantiated, StepComplete, StepFailed, Terminated};

/// Every mode but `Fatal` (the last of [`Mode::ALL`]).
const NOT_FATAL: &[Mode] = match Mode::ALL.split_last() {
    Some((Fatal, rest)) => rest,
    _ => panic!("Fatal is the last mode"),
};
/// Where values may be read: once initialization has begun.
const READABLE: &[Mode] = &[Initialization, StepComplete, StepFailed, Terminated, Error];
/// Where values may be written: until the first step has been taken from stepComplete.
const WRITABLE: &[Mode] = &[Instantiated, Initialization, StepComplete];
/// Where the status functions answer: after initialization, except after an error.
const STATUS: &[Mode] = &[StepComplete, StepFailed, Terminated];

macro_rules! functions {
    ($($(#[$doc:meta])* $f:ident = $name:literal: $modes:expr;)*) => {
        /// The FMI 2.0 functions that take an instance (`fmi2Component`).
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Function {
            $(#[doc = concat!("`", $name, "`.")] $(#[$doc])* $f,)*
        }

        impl Function {
            /// Every function of the table.
            pub const ALL: &'static [Function] = &[$(Function::$f,)*];

            /// The C name (`fmi2DoStep`).
            pub const fn name(self) -> &'static str {
                match self {
                    $(Function::$f => $name,)*
                }
            }

            /// The modes the function may be called in.
            pub const fn allowed(self) -> Modes {
                match self {
                    $(Function::$f => Modes::of($modes),)*
                }
            }
        }
    };
}

// The table: one row per function, `Variant = "C name": the modes it may be called in;`.
functions! {
    SetDebugLogging = "fmi2SetDebugLogging": NOT_FATAL;
    /// Also allowed in `Fatal`.
    FreeInstance = "fmi2FreeInstance": &Mode::ALL;
    SetupExperiment = "fmi2SetupExperiment": &[Instantiated];
    EnterInitializationMode = "fmi2EnterInitializationMode": &[Instantiated];
    ExitInitializationMode = "fmi2ExitInitializationMode": &[Initialization];
    Terminate = "fmi2Terminate": &[StepComplete, StepFailed];
    Reset = "fmi2Reset": NOT_FATAL;
    GetReal = "fmi2GetReal": READABLE;
    GetInteger = "fmi2GetInteger": READABLE;
    GetBoolean = "fmi2GetBoolean": READABLE;
    GetString = "fmi2GetString": READABLE;
    SetReal = "fmi2SetReal": WRITABLE;
    SetInteger = "fmi2SetInteger": WRITABLE;
    SetBoolean = "fmi2SetBoolean": WRITABLE;
    SetString = "fmi2SetString": WRITABLE;
    /// A model must exist.
    GetFmuState = "fmi2GetFMUstate": &[StepComplete, StepFailed, Terminated];
    SetFmuState = "fmi2SetFMUstate": NOT_FATAL;
    FreeFmuState = "fmi2FreeFMUstate": NOT_FATAL;
    SerializedFmuStateSize = "fmi2SerializedFMUstateSize": NOT_FATAL;
    SerializeFmuState = "fmi2SerializeFMUstate": NOT_FATAL;
    DeSerializeFmuState = "fmi2DeSerializeFMUstate": NOT_FATAL;
    GetDirectionalDerivative = "fmi2GetDirectionalDerivative": READABLE;
    SetRealInputDerivatives = "fmi2SetRealInputDerivatives": WRITABLE;
    GetRealOutputDerivatives = "fmi2GetRealOutputDerivatives": &[StepComplete, StepFailed, Terminated, Error];
    DoStep = "fmi2DoStep": &[StepComplete];
    /// Only in stepInProgress, which this FMU never enters.
    CancelStep = "fmi2CancelStep": &[];
    GetStatus = "fmi2GetStatus": STATUS;
    GetRealStatus = "fmi2GetRealStatus": STATUS;
    GetIntegerStatus = "fmi2GetIntegerStatus": STATUS;
    GetBooleanStatus = "fmi2GetBooleanStatus": STATUS;
    GetStringStatus = "fmi2GetStringStatus": STATUS;
}

/// A call of a function in a mode the table does not allow.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Misuse {
    /// The function called.
    pub function: Function,
    /// The instance's mode.
    pub mode: Mode,
}

impl std::fmt::Display for Misuse {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.mode == Fatal {
            return write!(
                f,
                "the instance had a fatal error; only fmi2FreeInstance is allowed"
            );
        }
        let allowed: Vec<String> = self
            .function
            .allowed()
            .iter()
            .map(|m| format!("{m:?}"))
            .collect();
        write!(
            f,
            "{} is not allowed in mode {:?} (allowed in: {})",
            self.function.name(),
            self.mode,
            if allowed.is_empty() {
                "no mode of this FMU".to_string()
            } else {
                allowed.join(", ")
            }
        )
    }
}

/// The one check of the table: may `function` be called in `mode`?
pub fn check(function: Function, mode: Mode) -> Result<(), Misuse> {
    if function.allowed().contains(mode) {
        Ok(())
    } else {
        Err(Misuse { function, mode })
    }
}

/// Whether a setter (allowed in `mode` by the table) may change the variable `name` of
/// `causality` (spec §4.2.4, the footnotes of the table): outputs never; fixed parameters until
/// fmi2ExitInitializationMode; inputs whenever the setter is allowed.
pub fn settable(name: &str, causality: Causality, mode: Mode) -> Result<(), String> {
    match causality {
        Causality::Output => Err(format!("{name} is an output and cannot be set")),
        Causality::Input => Ok(()),
        Causality::Parameter if matches!(mode, Instantiated | Initialization) => Ok(()),
        Causality::Parameter => Err(format!(
            "parameter {name} is fixed: set it before fmi2ExitInitializationMode (mode is {mode:?})"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The spec's table of §4.2.4 for co-simulation, written out independently of [`functions!`]
    /// (columns: instantiated, initializationMode, stepComplete, stepFailed, terminated, error,
    /// fatal; stepInProgress and stepCanceled left out), with this FMU's documented
    /// differences: the table must equal it.
    #[test]
    fn the_table_is_the_spec_table_with_the_documented_differences() {
        #[rustfmt::skip]
        let spec: &[(&str, [u8; 7])] = &[
            ("fmi2SetDebugLogging",          [1, 1, 1, 1, 1, 1, 0]),
            ("fmi2FreeInstance",             [1, 1, 1, 1, 1, 1, 0]),
            ("fmi2SetupExperiment",          [1, 0, 0, 0, 0, 0, 0]),
            ("fmi2EnterInitializationMode",  [1, 0, 0, 0, 0, 0, 0]),
            ("fmi2ExitInitializationMode",   [0, 1, 0, 0, 0, 0, 0]),
            ("fmi2Terminate",                [0, 0, 1, 1, 0, 0, 0]),
            ("fmi2Reset",                    [1, 1, 1, 1, 1, 1, 0]),
            ("fmi2GetReal",                  [0, 1, 1, 1, 1, 1, 0]),
            ("fmi2GetInteger",               [0, 1, 1, 1, 1, 1, 0]),
            ("fmi2GetBoolean",               [0, 1, 1, 1, 1, 1, 0]),
            ("fmi2GetString",                [0, 1, 1, 1, 1, 1, 0]),
            ("fmi2SetReal",                  [1, 1, 1, 0, 0, 0, 0]),
            ("fmi2SetInteger",               [1, 1, 1, 0, 0, 0, 0]),
            ("fmi2SetBoolean",               [1, 1, 1, 0, 0, 0, 0]),
            ("fmi2SetString",                [1, 1, 1, 0, 0, 0, 0]),
            ("fmi2GetFMUstate",              [1, 1, 1, 1, 1, 1, 0]),
            ("fmi2SetFMUstate",              [1, 1, 1, 1, 1, 1, 0]),
            ("fmi2FreeFMUstate",             [1, 1, 1, 1, 1, 1, 0]),
            ("fmi2SerializedFMUstateSize",   [1, 1, 1, 1, 1, 1, 0]),
            ("fmi2SerializeFMUstate",        [1, 1, 1, 1, 1, 1, 0]),
            ("fmi2DeSerializeFMUstate",      [1, 1, 1, 1, 1, 1, 0]),
            ("fmi2GetDirectionalDerivative", [0, 1, 1, 1, 1, 1, 0]),
            ("fmi2SetRealInputDerivatives",  [1, 1, 1, 0, 0, 0, 0]),
            ("fmi2GetRealOutputDerivatives", [0, 0, 1, 1, 1, 1, 0]),
            ("fmi2DoStep",                   [0, 0, 1, 0, 0, 0, 0]),
            ("fmi2CancelStep",               [0, 0, 0, 0, 0, 0, 0]),
            ("fmi2GetStatus",                [0, 0, 1, 1, 1, 0, 0]),
            ("fmi2GetRealStatus",            [0, 0, 1, 1, 1, 0, 0]),
            ("fmi2GetIntegerStatus",         [0, 0, 1, 1, 1, 0, 0]),
            ("fmi2GetBooleanStatus",         [0, 0, 1, 1, 1, 0, 0]),
            ("fmi2GetStringStatus",          [0, 0, 1, 1, 1, 0, 0]),
        ];
        // (function, mode, allowed here) where this FMU differs from the spec
        let differences = [
            ("fmi2FreeInstance", Fatal, true),
            ("fmi2GetFMUstate", Instantiated, false),
            ("fmi2GetFMUstate", Initialization, false),
            ("fmi2GetFMUstate", Error, false),
        ];
        assert_eq!(spec.len(), Function::ALL.len());
        for &f in Function::ALL {
            let row = spec.iter().find(|r| r.0 == f.name());
            let row = row
                .unwrap_or_else(|| panic!("{} not in the spec table", f.name()))
                .1;
            for (k, mode) in Mode::ALL.into_iter().enumerate() {
                let expected = differences
                    .iter()
                    .find(|d| d.0 == f.name() && d.1 == mode)
                    .map_or(row[k] == 1, |d| d.2);
                assert_eq!(check(f, mode).is_ok(), expected, "{} in {mode:?}", f.name());
            }
        }
    }

    #[test]
    fn misuse_messages_name_the_function_the_mode_and_the_allowed_modes() {
        let e = check(Function::DoStep, Instantiated).unwrap_err();
        assert_eq!(
            e.to_string(),
            "fmi2DoStep is not allowed in mode Instantiated (allowed in: StepComplete)"
        );
        let e = check(Function::CancelStep, StepComplete).unwrap_err();
        assert!(e.to_string().contains("no mode of this FMU"), "{e}");
        let e = check(Function::GetReal, Fatal).unwrap_err();
        assert!(e.to_string().contains("only fmi2FreeInstance"), "{e}");
    }

    #[test]
    fn outputs_are_never_settable_and_parameters_only_before_initialization_ends() {
        assert!(settable("Fx", Causality::Output, Instantiated).is_err());
        assert!(settable("ax", Causality::Input, StepComplete).is_ok());
        assert!(settable("dp", Causality::Parameter, Initialization).is_ok());
        let e = settable("dp", Causality::Parameter, StepComplete).unwrap_err();
        assert!(e.contains("fixed"), "{e}");
    }
}
