//! The variable table (docs/fmu.md, "Variables"): the single source of truth for the FMU
//! interface.
//!
//! [`VARIABLES`] drives the value storage of an instance, the get/set dispatch in
//! `fmi2Get*`/`fmi2Set*`, the mapping of parameters onto a [`Scene`] ([`SceneLink`]), and the
//! generated `modelDescription.xml` (names, value references, causality, units, descriptions,
//! start values, ModelStructure). The value reference of a variable is its index in the table;
//! the same table generates one typed constant per variable ([`AX`], [`FX`], [`SCREENS`], ...),
//! through which the model reads and writes values, so no variable is looked up by name. The
//! parameters start at their values in [`default_scene`], so no default is written here.

use crate::ffi::Fmi2ValueReference;
use crate::shell::scalar::{BooleanVr, RealVr, StringVr, TypedVr, Var};
use std::sync::LazyLock;
use tld_solver::{Scene, Screen};

/// The types of the table's rows and the log categories the model description declares, for
/// readers of the table.
pub use crate::shell::{
    logging::LOG_CATEGORIES,
    scalar::{Causality, Kind, Start},
};

/// Where a parameter lands in the [`Scene`], how its effective value is read back, and the
/// dotted scene field its validation problems carry (`Scene::validate`).
#[derive(Clone, Copy)]
pub enum SceneLink {
    /// Not a parameter (inputs, outputs).
    None,
    /// A Real scene field: setter, getter, field name.
    Real(fn(&mut Scene, f64), fn(&Scene) -> f64, &'static str),
    /// A Boolean scene field.
    Boolean(fn(&mut Scene, bool), fn(&Scene) -> bool, &'static str),
    /// A Real field of every screen: set on each, read back from the first (the start value
    /// when there are no screens).
    ScreenReal(fn(&mut Screen, f64), fn(&Screen) -> f64, &'static str),
    /// The screen positions, fractions of L as text (`parse_screens`).
    Screens(&'static str),
    /// The accuracy preset (overrides dp and dt).
    Preset(&'static str),
    /// The scene the other parameters override: TOML text or a file (`scene_source`).
    Scene(&'static str),
}

impl SceneLink {
    /// The scene field, if any.
    pub const fn field(&self) -> Option<&'static str> {
        match self {
            SceneLink::None => None,
            SceneLink::Real(_, _, f)
            | SceneLink::Boolean(_, _, f)
            | SceneLink::ScreenReal(_, _, f)
            | SceneLink::Screens(f)
            | SceneLink::Preset(f)
            | SceneLink::Scene(f) => Some(f),
        }
    }

    /// The start value of a parameter with this link: its value in `defaults` (the first
    /// screen's for a per-screen field, a default screen's when there is none; the positions of
    /// the screens as text; no preset as ""). The `scene` parameter starts empty (= `defaults`).
    fn start_in(&self, defaults: &Scene) -> Start {
        match self {
            SceneLink::None => Start::None,
            SceneLink::Real(_, get, _) => Start::Real(get(defaults)),
            SceneLink::Boolean(_, get, _) => Start::Boolean(get(defaults)),
            SceneLink::ScreenReal(_, get, _) => {
                Start::Real(get(defaults.screens.first().unwrap_or(&Screen::default())))
            }
            SceneLink::Screens(_) => {
                let xs: Vec<String> = defaults.screens.iter().map(|s| s.x.to_string()).collect();
                // built once per process (the table is a static)
                Start::Str(Box::leak(xs.join(",").into_boxed_str()))
            }
            SceneLink::Preset(_) => match &defaults.numerics.preset {
                Some(p) => Start::Str(Box::leak(p.clone().into_boxed_str())),
                None => Start::Str(""),
            },
            SceneLink::Scene(_) => Start::Str(""),
        }
    }

    /// The base type of the variables this link can serve (`None`: any).
    const fn kind(&self) -> Option<Kind> {
        match self {
            SceneLink::None => None,
            SceneLink::Real(..) | SceneLink::ScreenReal(..) => Some(Kind::Real),
            SceneLink::Boolean(..) => Some(Kind::Boolean),
            SceneLink::Screens(_) | SceneLink::Preset(_) | SceneLink::Scene(_) => {
                Some(Kind::String)
            }
        }
    }
}

impl std::fmt::Debug for SceneLink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.field().unwrap_or("None"))
    }
}

const fn input(name: &'static str, description: &'static str) -> Var<SceneLink> {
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

const fn output(
    name: &'static str,
    unit: &'static str,
    description: &'static str,
    depends_on: &'static [Fmi2ValueReference],
) -> Var<SceneLink> {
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

/// A parameter; its start value is the value of the default scene (`Scene::t3_with_screens()`,
/// see [`VARIABLES`]), so the defaults are written once, in the solver's scene.
const fn parameter(
    name: &'static str,
    kind: Kind,
    unit: Option<&'static str>,
    description: &'static str,
    link: SceneLink,
) -> Var<SceneLink> {
    Var {
        name,
        kind,
        causality: Causality::Parameter,
        unit,
        description,
        start: Start::None,
        depends_on: &[],
        link,
    }
}

const fn real(
    name: &'static str,
    unit: &'static str,
    description: &'static str,
    link: SceneLink,
) -> Var<SceneLink> {
    parameter(name, Kind::Real, Some(unit), description, link)
}

const fn boolean(name: &'static str, description: &'static str, link: SceneLink) -> Var<SceneLink> {
    parameter(name, Kind::Boolean, None, description, link)
}

const fn string(name: &'static str, description: &'static str, link: SceneLink) -> Var<SceneLink> {
    parameter(name, Kind::String, None, description, link)
}

/// One row per variable, `CONSTANT: TypeOfReference = constructor("name", ...)`, in
/// value-reference order: generates the typed constants and the table, and checks at compile
/// time that each constant's type and each row's link match the row's base type.
macro_rules! variables {
    ($($konst:ident: $ty:ident = $ctor:ident($name:literal $(, $arg:expr)*);)*) => {
        #[allow(non_camel_case_types, clippy::upper_case_acronyms, dead_code)]
        #[repr(u32)]
        enum Index {
            $($konst,)*
        }

        $(
            #[doc = concat!("Value reference of `", $name, "`.")]
            pub const $konst: $ty = $ty(Index::$konst as u32);
        )*

        const TABLE: &[Var<SceneLink>] = &[$($ctor($name $(, $arg)*),)*];

        const _: () = {
            $(
                assert!(
                    TABLE[$konst.0 as usize].kind as u8 == <$ty as TypedVr>::KIND as u8,
                    concat!("the constant of ", $name, " has another base type")
                );
            )*
            let mut i = 0;
            while i < TABLE.len() {
                if let Some(k) = TABLE[i].link.kind() {
                    assert!(k as u8 == TABLE[i].kind as u8, "a link of another base type");
                }
                i += 1;
            }
        };
    };
}

variables! {
    AX: RealVr = input("ax", "Absolute horizontal acceleration of the tank along L (m/s2)");
    AZ: RealVr = input("az", "Absolute vertical acceleration of the tank, up positive, gravity excluded (m/s2)");
    FX: RealVr = output("Fx", "N", "Horizontal force of the liquid (walls + screens) on the tank, times breadth b; rigid liquid: -m_w ax", &[]);
    FZ: RealVr = output("Fz", "N", "Vertical force of the liquid on the tank, up positive; at rest -rho g h L b", &[]);
    ETA_LEFT: RealVr = output("eta_left", "m", "Free-surface elevation above the still level at x = 0.05 L (default probe 1, D14)", &[]);
    ETA_CENTER: RealVr = output("eta_center", "m", "Free-surface elevation above the still level at x = 0.5 L (default probe 2, D14)", &[]);
    ETA_RIGHT: RealVr = output("eta_right", "m", "Free-surface elevation above the still level at x = 0.95 L (default probe 3, D14)", &[]);
    FLUID_INSIDE: RealVr = output("fluid_inside", "1", "Fraction of fluid particles inside the tank box (containment health, 1 = all)", &[]);
    L: RealVr = real("L", "m", "Tank interior length along the excitation",
        SceneLink::Real(|s, v| s.tank.length = v, |s| s.tank.length, "tank.length"));
    B: RealVr = real("b", "m", "Tank breadth across the excitation (2-D forces are multiplied by it)",
        SceneLink::Real(|s, v| s.tank.breadth = v, |s| s.tank.breadth, "tank.breadth"));
    H_DEPTH: RealVr = real("h", "m", "Still-water depth",
        SceneLink::Real(|s, v| s.tank.depth = v, |s| s.tank.depth, "tank.depth"));
    H_TANK: RealVr = real("H", "m", "Tank interior height (side walls; lid height when ceiling)",
        SceneLink::Real(|s, v| s.tank.height = v, |s| s.tank.height, "tank.height"));
    CEILING: BooleanVr = boolean("ceiling", "A lid at H (limited freeboard); false = open top",
        SceneLink::Boolean(|s, v| s.tank.ceiling = v, |s| s.tank.ceiling, "tank.ceiling"));
    SCREENS: StringVr = string("screens", "Screen positions as fractions of L separated by commas or semicolons (or, without either, by blanks), e.g. \"0.4,0.6\"; empty = no screens",
        SceneLink::Screens("screens[].x"));
    CL: RealVr = real("Cl", "1", "Screen pressure-loss coefficient (all screens, D12)",
        SceneLink::ScreenReal(|sc, v| sc.cl = v, |sc| sc.cl, "screens[].cl"));
    CM: RealVr = real("Cm", "1", "Screen added-mass coefficient (all screens, D12); acts only on screens whose area (a scene field, 0 by default) is > 0",
        SceneLink::ScreenReal(|sc, v| sc.cm = v, |sc| sc.cm, "screens[].cm"));
    DP: RealVr = real("dp", "m", "Particle spacing (overridden by preset)",
        SceneLink::Real(|s, v| s.numerics.dp = v, |s| s.numerics.dp, "numerics.dp"));
    H_DP: RealVr = real("h_dp", "1", "Smoothing length over particle spacing h/dp (D1)",
        SceneLink::Real(|s, v| s.numerics.h_dp = v, |s| s.numerics.h_dp, "numerics.h_dp"));
    DT: RealVr = real("dt", "s", "Internal SPH time step: the liquid advances on its own grid of steps dt, whatever the communication steps (overridden by preset; left unset, capped at the tank's stable step)",
        SceneLink::Real(|s, v| s.numerics.dt = v, |s| s.numerics.dt, "numerics.dt"));
    RHO: RealVr = real("rho", "kg/m3", "Liquid density",
        SceneLink::Real(|s, v| s.liquid.rho = v, |s| s.liquid.rho, "liquid.rho"));
    NU: RealVr = real("nu", "m2/s", "Kinematic viscosity (0 switches viscosity off)",
        SceneLink::Real(|s, v| s.liquid.nu = v, |s| s.liquid.nu, "liquid.nu"));
    G: RealVr = real("g", "m/s2", "Gravitational acceleration along -z",
        SceneLink::Real(|s, v| s.liquid.g = v, |s| s.liquid.g, "liquid.g"));
    SCENE: StringVr = string("scene", "Optional scene (TOML): inline TOML text (any text with a line break, [ or =), or a TOML file named in the FMU's resources/, by an absolute path or a file: URI; empty = the default T3 tank; scalars set by the host override it",
        SceneLink::Scene("scene"));
    PRESET: StringVr = string("preset", "Accuracy preset draft, standard, fine (explicit pressure) or accurate (converged pressure); overrides dp, dt and the pressure scheme; empty = use dp and dt",
        SceneLink::Preset("numerics.preset"));
}

/// The scene whose values are the start values of the parameters: the thesis T3 tank with
/// screens at 0.4 L and 0.6 L (Table 3.2 of the thesis).
pub fn default_scene() -> Scene {
    Scene::t3_with_screens()
}

/// The FMU's variables in value-reference order: the rows of the table, each parameter starting
/// at its value in [`default_scene`] (so every default is written once, in the solver's scene).
pub static VARIABLES: LazyLock<Vec<Var<SceneLink>>> = LazyLock::new(|| {
    let defaults = default_scene();
    TABLE
        .iter()
        .map(|v| match v.causality {
            Causality::Parameter => Var {
                start: v.link.start_in(&defaults),
                ..v.clone()
            },
            _ => v.clone(),
        })
        .collect()
});

/// The wave-height outputs, probes 1–3 (D14).
pub const ETA: [RealVr; 3] = [ETA_LEFT, ETA_CENTER, ETA_RIGHT];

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
    VARIABLES
        .iter()
        .find(|v| v.link.field() == Some(norm.as_str()))
        .map(|v| v.name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_unique_units_declared_inputs_and_parameters_start_with_their_type() {
        let mut names: Vec<_> = VARIABLES.iter().map(|v| v.name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), VARIABLES.len());
        for v in VARIABLES.iter() {
            let start_kind = match v.start {
                Start::Real(_) => Some(Kind::Real),
                Start::Boolean(_) => Some(Kind::Boolean),
                Start::Str(_) => Some(Kind::String),
                Start::None => None,
            };
            let expected = (v.causality != Causality::Output).then_some(v.kind);
            assert_eq!(start_kind, expected, "start of {}", v.name);
            if let Some(u) = v.unit {
                assert!(
                    UNITS.iter().any(|(n, _)| *n == u),
                    "unit {u} of {} not declared",
                    v.name
                );
            }
            for &d in v.depends_on {
                assert_eq!(VARIABLES[d as usize].causality, Causality::Input);
            }
            assert_eq!(
                v.causality == Causality::Parameter,
                v.link.field().is_some(),
                "{}: parameters and only they have a scene link",
                v.name
            );
        }
    }

    /// The start values are those of the default scene, the per-screen ones those of its first
    /// screen, the positions its screens' as text.
    #[test]
    fn parameters_start_at_the_default_scene() {
        let s = default_scene();
        let start = |vr: usize| VARIABLES[vr].start;
        assert_eq!(start(L.index()), Start::Real(s.tank.length));
        assert_eq!(start(CEILING.index()), Start::Boolean(s.tank.ceiling));
        assert_eq!(start(CL.index()), Start::Real(s.screens[0].cl));
        assert_eq!(start(CM.index()), Start::Real(s.screens[0].cm));
        assert_eq!(start(SCREENS.index()), Start::Str("0.4,0.6"));
        assert_eq!(start(PRESET.index()), Start::Str(""));
        assert_eq!(start(SCENE.index()), Start::Str(""));
        assert_eq!(start(AX.index()), Start::Real(0.0));
        assert_eq!(start(FX.index()), Start::None);
    }

    #[test]
    fn constants_name_their_rows() {
        assert_eq!(VARIABLES[AX.index()].name, "ax");
        assert_eq!(VARIABLES[FLUID_INSIDE.index()].name, "fluid_inside");
        assert_eq!(VARIABLES[H_DEPTH.index()].name, "h");
        assert_eq!(VARIABLES[H_TANK.index()].name, "H");
        assert_eq!(VARIABLES[PRESET.index()].name, "preset");
        assert_eq!(PRESET.index(), VARIABLES.len() - 1);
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
