//! FMI scalar variables as the shell sees them: descriptors ([`Var`]) and typed value
//! references ([`RealVr`], [`BooleanVr`], [`StringVr`]).
//!
//! A model declares its variables as a table of [`Var`] in value-reference order (the value
//! reference of a variable is its index) and names them by typed constants, so reading a Real
//! through a Boolean reference does not compile. `L` is what the model attaches to each row (how
//! a parameter reaches its own data); the shell never looks at it.

use crate::ffi::Fmi2ValueReference;

/// FMI base type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// `fmi2Real`.
    Real,
    /// `fmi2Boolean`.
    Boolean,
    /// `fmi2String`.
    String,
}

/// FMI causality (with the variability the shell gives it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// `causality="input" variability="continuous"`, settable between steps.
    Input,
    /// `causality="output" variability="continuous" initial="calculated"`.
    Output,
    /// `causality="parameter" variability="fixed" initial="exact"`: settable until
    /// fmi2ExitInitializationMode.
    Parameter,
}

/// Start value as a constant in the table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    /// Real start value.
    Real(f64),
    /// Boolean start value.
    Boolean(bool),
    /// String start value.
    Str(&'static str),
    /// No start value (calculated outputs start at 0, false or "").
    None,
}

/// One scalar variable.
#[derive(Clone, Debug)]
pub struct Var<L: 'static> {
    /// Variable name.
    pub name: &'static str,
    /// Base type.
    pub kind: Kind,
    /// Causality.
    pub causality: Causality,
    /// Unit name (declared in UnitDefinitions), if any.
    pub unit: Option<&'static str>,
    /// Description shown by hosts.
    pub description: &'static str,
    /// Start value (required for inputs and parameters).
    pub start: Start,
    /// Value references of the inputs an output depends on directly (ModelStructure).
    pub depends_on: &'static [Fmi2ValueReference],
    /// The model's own data about the variable (for parameters: where the value goes).
    pub link: L,
}

/// A value reference that knows the base type of its variable.
pub trait TypedVr: Copy {
    /// The base type.
    const KIND: Kind;
    /// The value reference of a variable of this type (checked by the caller).
    fn from_vr(vr: Fmi2ValueReference) -> Self;
    /// The raw value reference.
    fn vr(self) -> Fmi2ValueReference;
    /// The index of the variable in its table (= the value reference).
    fn index(self) -> usize {
        self.vr() as usize
    }
}

macro_rules! typed_vr {
    ($(#[$doc:meta])* $name:ident, $kind:ident) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub struct $name(pub Fmi2ValueReference);

        impl TypedVr for $name {
            const KIND: Kind = Kind::$kind;
            fn from_vr(vr: Fmi2ValueReference) -> Self {
                $name(vr)
            }
            fn vr(self) -> Fmi2ValueReference {
                self.0
            }
        }
    };
}

typed_vr!(
    /// The value reference of a Real variable.
    RealVr,
    Real
);
typed_vr!(
    /// The value reference of a Boolean variable.
    BooleanVr,
    Boolean
);
typed_vr!(
    /// The value reference of a String variable.
    StringVr,
    String
);

/// The index of the variable `vr` names if it has type `T`, else an error naming both types.
pub fn lookup<T: TypedVr, L>(vars: &[Var<L>], vr: Fmi2ValueReference) -> Result<T, String> {
    match vars.get(vr as usize) {
        Some(v) if v.kind == T::KIND => Ok(T::from_vr(vr)),
        Some(v) => Err(format!(
            "value reference {vr} is {} of type {:?}, not {:?}",
            v.name,
            v.kind,
            T::KIND
        )),
        None => Err(format!(
            "no {:?} variable with value reference {vr}",
            T::KIND
        )),
    }
}
