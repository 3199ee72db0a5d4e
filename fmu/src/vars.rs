//! The variable table (DESIGN §2): the single source of truth for the FMU interface.
//!
//! [`VARIABLES`] drives the value storage of an instance, the get/set dispatch in
//! `fmi2Get*`/`fmi2Set*`, the mapping of parameters onto a [`Scene`], and the generated
//! `modelDescription.xml` (names, value references, causality, units, descriptions, start values,
//! ModelStructure). The value reference of a variable is its index in the table.

use tld_solver::Scene;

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

/// FMI causality (with the variability this FMU gives it).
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

/// A start (or current) value.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// Real value.
    Real(f64),
    /// Boolean value.
    Boolean(bool),
    /// String value.
    String(String),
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
    /// No start value (calculated outputs).
    None,
}

impl Start {
    /// The run-time value this start value initialises (outputs start at 0 / false / "").
    pub fn value(&self, kind: Kind) -> Value {
        match (self, kind) {
            (Start::Real(x), _) => Value::Real(*x),
            (Start::Boolean(b), _) => Value::Boolean(*b),
            (Start::Str(s), _) => Value::String((*s).to_string()),
            (Start::None, Kind::Real) => Value::Real(0.0),
            (Start::None, Kind::Boolean) => Value::Boolean(false),
            (Start::None, Kind::String) => Value::String(String::new()),
        }
    }
}

/// Where a parameter lands in the [`Scene`], and how its effective value is read back.
#[derive(Clone, Copy)]
pub enum SceneLink {
    /// Not a scene scalar (inputs, outputs, and the string parameters handled by `params`).
    None,
    /// A Real scene field: setter, getter, dotted field name reported by `Scene::validate`.
    Real(fn(&mut Scene, f64), fn(&Scene) -> f64, &'static str),
    /// A Boolean scene field.
    Boolean(fn(&mut Scene, bool), fn(&Scene) -> bool, &'static str),
    /// A string parameter interpreted by `params` (screens, scene, preset); the scene-field
    /// prefix its validation problems carry (e.g. `screens`).
    Special(&'static str),
}

impl std::fmt::Debug for SceneLink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SceneLink::None => write!(f, "None"),
            SceneLink::Real(_, _, n) | SceneLink::Boolean(_, _, n) | SceneLink::Special(n) => {
                write!(f, "{n}")
            }
        }
    }
}

/// One scalar variable of the FMU.
#[derive(Clone, Debug)]
pub struct Var {
    /// Variable name (fixed contract, DESIGN §2).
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
    /// Names of the inputs an output depends on directly (ModelStructure). None here: the
    /// outputs are those of the last completed internal step, so ax, az set at a communication
    /// point act only through the next doStep (docs/fmu.md).
    pub depends_on: &'static [&'static str],
    /// Mapping onto the scene (parameters only).
    pub link: SceneLink,
}

macro_rules! real_param {
    ($name:expr, $unit:expr, $start:expr, $desc:expr, $field:expr, |$s:ident, $v:ident| $set:expr, |$g:ident| $get:expr) => {
        Var {
            name: $name,
            kind: Kind::Real,
            causality: Causality::Parameter,
            unit: $unit,
            description: $desc,
            start: Start::Real($start),
            depends_on: &[],
            link: SceneLink::Real(|$s: &mut Scene, $v: f64| $set, |$g: &Scene| $get, $field),
        }
    };
}

const fn output(
    name: &'static str,
    unit: &'static str,
    description: &'static str,
    depends_on: &'static [&'static str],
) -> Var {
    Var {
        name,
        kind: Kind::Real,
        causality: Causality::Output,
        unit: Some(unit),
        description,
        start: Start::None,
        depends_on,
        link: SceneLink::None,
    }
}

const fn input(name: &'static str, description: &'static str) -> Var {
    Var {
        name,
        kind: Kind::Real,
        causality: Causality::Input,
        unit: Some("m/s2"),
        description,
        start: Start::Real(0.0),
        depends_on: &[],
        link: SceneLink::None,
    }
}

/// The FMU's variables in value-reference order (DESIGN §2; defaults = thesis T3 tank, Table 3.2).
pub static VARIABLES: &[Var] = &[
    input("ax", "Absolute horizontal acceleration of the tank along L (m/s2)"),
    input("az", "Absolute vertical acceleration of the tank, up positive, gravity excluded (m/s2)"),
    output("Fx", "N", "Horizontal force of the liquid (walls + screens) on the tank, times breadth b; rigid liquid: -m_w ax", &[]),
    output("Fz", "N", "Vertical force of the liquid on the tank, up positive; at rest -rho g h L b", &[]),
    output("eta_left", "m", "Free-surface elevation above the still level at x = 0.05 L (default probe 1, D14)", &[]),
    output("eta_center", "m", "Free-surface elevation above the still level at x = 0.5 L (default probe 2, D14)", &[]),
    output("eta_right", "m", "Free-surface elevation above the still level at x = 0.95 L (default probe 3, D14)", &[]),
    output("fluid_inside", "1", "Fraction of fluid particles inside the tank box (containment health, 1 = all)", &[]),
    real_param!("L", Some("m"), 0.966, "Tank interior length along the excitation", "tank.length",
        |s, v| s.tank.length = v, |s| s.tank.length),
    real_param!("b", Some("m"), 0.966, "Tank breadth across the excitation (2-D forces are multiplied by it)", "tank.breadth",
        |s, v| s.tank.breadth = v, |s| s.tank.breadth),
    real_param!("h", Some("m"), 0.119, "Still-water depth", "tank.depth",
        |s, v| s.tank.depth = v, |s| s.tank.depth),
    real_param!("H", Some("m"), 0.42, "Tank interior height (side walls; lid height when ceiling)", "tank.height",
        |s, v| s.tank.height = v, |s| s.tank.height),
    Var {
        name: "ceiling",
        kind: Kind::Boolean,
        causality: Causality::Parameter,
        unit: None,
        description: "A lid at H (limited freeboard); false = open top",
        start: Start::Boolean(false),
        depends_on: &[],
        link: SceneLink::Boolean(|s, v| s.tank.ceiling = v, |s| s.tank.ceiling, "tank.ceiling"),
    },
    Var {
        name: "screens",
        kind: Kind::String,
        causality: Causality::Parameter,
        unit: None,
        description: "Screen positions as comma-separated fractions of L, e.g. \"0.4,0.6\"; empty = no screens",
        start: Start::Str("0.4,0.6"),
        depends_on: &[],
        link: SceneLink::Special("screens[].x"),
    },
    real_param!("Cl", Some("1"), 2.16, "Screen pressure-loss coefficient (all screens, D12)", "screens[].cl",
        |s, v| s.screens.iter_mut().for_each(|sc| sc.cl = v), |s| s.screens.first().map_or(2.16, |sc| sc.cl)),
    real_param!("Cm", Some("1"), 0.0, "Screen added-mass coefficient (all screens, D12)", "screens[].cm",
        |s, v| s.screens.iter_mut().for_each(|sc| sc.cm = v), |s| s.screens.first().map_or(0.0, |sc| sc.cm)),
    real_param!("dp", Some("m"), 0.007, "Particle spacing (overridden by preset)", "numerics.dp",
        |s, v| s.numerics.dp = v, |s| s.numerics.dp),
    real_param!("h_dp", Some("1"), 1.4, "Smoothing length over particle spacing h/dp (D1)", "numerics.h_dp",
        |s, v| s.numerics.h_dp = v, |s| s.numerics.h_dp),
    real_param!("dt", Some("s"), 5.0e-4, "Internal SPH time step: the liquid advances on its own grid of steps dt, whatever the communication steps (overridden by preset)", "numerics.dt",
        |s, v| s.numerics.dt = v, |s| s.numerics.dt),
    real_param!("rho", Some("kg/m3"), 1000.0, "Liquid density", "liquid.rho",
        |s, v| s.liquid.rho = v, |s| s.liquid.rho),
    real_param!("nu", Some("m2/s"), 1.0e-6, "Kinematic viscosity (0 switches viscosity off)", "liquid.nu",
        |s, v| s.liquid.nu = v, |s| s.liquid.nu),
    real_param!("g", Some("m/s2"), 9.81, "Gravitational acceleration along -z", "liquid.g",
        |s, v| s.liquid.g = v, |s| s.liquid.g),
    Var {
        name: "scene",
        kind: Kind::String,
        causality: Causality::Parameter,
        unit: None,
        description: "Optional scene file (TOML): a name in the FMU's resources/ or an absolute path; scalars set by the host override it",
        start: Start::Str(""),
        depends_on: &[],
        link: SceneLink::Special("scene"),
    },
    Var {
        name: "preset",
        kind: Kind::String,
        causality: Causality::Parameter,
        unit: None,
        description: "Accuracy preset draft, standard, fine (explicit pressure) or accurate (converged pressure); overrides dp, dt and the pressure scheme; empty = use dp and dt",
        start: Start::Str(""),
        depends_on: &[],
        link: SceneLink::Special("numerics.preset"),
    },
];

/// Units declared in UnitDefinitions: name and SI base-unit exponents (kg, m, s).
pub static UNITS: &[(&str, [i32; 3])] = &[
    ("1", [0, 0, 0]),
    ("N", [1, 1, -2]),
    ("kg/m3", [1, -3, 0]),
    ("m", [0, 1, 0]),
    ("m/s2", [0, 1, -2]),
    ("m2/s", [0, 2, -1]),
    ("s", [0, 0, 1]),
];

/// Log categories declared in the model description (FMI 2.0 §2.2.4) with their descriptions.
pub static LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logEvents",
        "Mode changes, parameter resolution, scene summary, state save/restore",
    ),
    ("logStatusWarning", "Warnings"),
    (
        "logStatusError",
        "Errors: wrong call order, invalid parameters or inputs, failed steps",
    ),
    (
        "logStatusFatal",
        "Fatal errors: internal panics caught at the C boundary",
    ),
    ("logAll", "Everything"),
];

/// Value reference (= table index) of a variable by name.
pub fn vr(name: &str) -> Option<u32> {
    VARIABLES
        .iter()
        .position(|v| v.name == name)
        .map(|i| i as u32)
}

/// Value reference of a variable that must exist (panics otherwise; for internal constants).
pub fn vr_of(name: &str) -> u32 {
    vr(name).unwrap_or_else(|| panic!("no variable {name}"))
}

/// The variable named by a dotted scene field of `Scene::validate` (e.g. `tank.depth` → `h`,
/// `screens[1].x` → `screens`), if the FMU exposes it.
pub fn var_for_scene_field(field: &str) -> Option<&'static str> {
    // Drop indices: `screens[1].x` → `screens[].x`.
    let mut norm = String::with_capacity(field.len());
    let mut in_index = false;
    for c in field.chars() {
        match c {
            '[' => {
                in_index = true;
                norm.push(c);
            }
            ']' => {
                in_index = false;
                norm.push(c);
            }
            _ if in_index => {}
            _ => norm.push(c),
        }
    }
    VARIABLES.iter().find_map(|v| match v.link {
        SceneLink::Real(_, _, f) | SceneLink::Boolean(_, _, f) | SceneLink::Special(f)
            if f == norm =>
        {
            Some(v.name)
        }
        _ => None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_unique_and_starts_match_t3_with_screens() {
        let mut names: Vec<_> = VARIABLES.iter().map(|v| v.name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), VARIABLES.len());
        let t3 = Scene::t3_with_screens();
        for v in VARIABLES {
            if let (SceneLink::Real(_, get, _), Start::Real(x)) = (v.link, v.start) {
                assert_eq!(
                    get(&t3),
                    x,
                    "start of {} differs from Scene::t3_with_screens()",
                    v.name
                );
            }
            if let Some(u) = v.unit {
                assert!(
                    UNITS.iter().any(|(n, _)| *n == u),
                    "unit {u} of {} not declared",
                    v.name
                );
            }
            for d in v.depends_on {
                assert_eq!(VARIABLES[vr_of(d) as usize].causality, Causality::Input);
            }
        }
    }

    #[test]
    fn scene_fields_map_to_variables() {
        assert_eq!(var_for_scene_field("tank.depth"), Some("h"));
        assert_eq!(var_for_scene_field("screens[1].x"), Some("screens"));
        assert_eq!(var_for_scene_field("screens[0].cl"), Some("Cl"));
        assert_eq!(var_for_scene_field("numerics.dp"), Some("dp"));
        assert_eq!(var_for_scene_field("walls.layers"), None);
    }
}
