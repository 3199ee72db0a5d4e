//! Scene description (docs/scene.md): tank, liquid, numerics, walls, containment, screens,
//! probes and excitation, read from TOML with serde. Every field has a default equal to
//! the thesis's T3 tank (chapter 3, Table 3.2), so an empty file is a valid scene.
//!
//! [`Scene::validate`] reports every problem at once, each naming the field and the reason.

use crate::num::num;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Rectangular tank geometry (m). x runs from the left wall (0) to the right wall (L), z up.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Tank {
    /// Interior length L along the excitation (m).
    pub length: f64,
    /// Breadth b across the excitation (m); 2-D forces are multiplied by it.
    pub breadth: f64,
    /// Still-water depth h (m).
    pub depth: f64,
    /// Interior height H (m): height of the side walls, and of the lid when `ceiling`.
    pub height: f64,
    /// A lid at `height` (limited freeboard, thesis chapter 5).
    pub ceiling: bool,
}

impl Default for Tank {
    fn default() -> Self {
        Self {
            length: 0.966,
            breadth: 0.966,
            depth: 0.119,
            height: 0.42,
            ceiling: false,
        }
    }
}

/// Liquid properties.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Liquid {
    /// Reference density rho0 (kg/m3).
    pub rho: f64,
    /// Kinematic viscosity nu (m2/s); 0 switches the viscous term off (no cost).
    pub nu: f64,
    /// Gravitational acceleration g (m/s2), acting along -z.
    pub g: f64,
}

impl Default for Liquid {
    fn default() -> Self {
        Self {
            rho: 1000.0,
            nu: 1.0e-6,
            g: 9.81,
        }
    }
}

/// Source of the intermediate density rho* in the PPE blend
/// (docs/model.md#d6-intermediate-density).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DensityOption {
    /// Kernel-summation density at x*, normalised by the full-lattice sum: a real volume-drift correction.
    Summation,
    /// Continuity density rho0 + dt sum m u*_ij . grad W (Nomeritae 2016): identical to the divergence term.
    Continuity,
}

/// Which D13 estimate is reported as the tank force.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ForceMethod {
    /// Change of fluid momentum plus body forces (D13 cross-check form, eq. 6.24–6.25): smooth, gives Fz.
    Momentum,
    /// Sum of the fluid–wall pair pressure forces plus the screen reactions (Green 2016).
    Walls,
}

/// The pressure step (D7–D10).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum PressureScheme {
    /// The thesis's explicit scheme: one Jacobi update of the PPE per step (D8), P = 0 on the
    /// surface particles (D9), the symmetric pressure gradient (D3).
    #[default]
    Explicit,
    /// The PPE solved to a tolerance every step, with P = 0 at the real free surface, the
    /// void-aware pressure gradient and particle shifting (`crate::ppe`; options in
    /// `numerics.converged`).
    Converged,
}

/// Most Krylov iterations per step accepted in `numerics.converged.max_iterations`.
pub const MAX_PPE_ITERATIONS: usize = 10_000;

/// Largest accepted shifting coefficient `numerics.converged.shifting`.
pub const MAX_SHIFTING: f64 = 10.0;

/// Options of the converged pressure scheme (`numerics.pressure = "converged"`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ConvergedOptions {
    /// Relative residual at which the PPE solve stops, ||b - A P|| <= tolerance ||b||.
    pub tolerance: f64,
    /// Most Krylov iterations per step (the step fails beyond them).
    pub max_iterations: usize,
    /// Particle-shifting coefficient A of dr = -A h |u| dt grad C (0 = no shifting).
    pub shifting: f64,
    /// Weight α of the density-invariance term of the converged PPE source,
    /// div u*/dt + α (ρ0 − ρ*)/(ρ0 τ²) with τ = 2 ms (a weight α (dt/τ)² per step, at most 1;
    /// the term does not depend on dt), with the summation density (D6; with the continuity
    /// density the source is div u*/dt).
    pub density_blend: f64,
}

impl Default for ConvergedOptions {
    fn default() -> Self {
        Self {
            tolerance: 1.0e-4,
            max_iterations: 500,
            shifting: 2.0,
            density_blend: 0.05,
        }
    }
}

/// Numerical parameters (D1–D10).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Numerics {
    /// Named preset (`draft`, `standard`, `fine`); when set it overrides dp and dt (see `presets`).
    pub preset: Option<String>,
    /// Particle spacing dp (m).
    pub dp: f64,
    /// Smoothing length over particle spacing, h/dp.
    pub h_dp: f64,
    /// Internal SPH time step (s): `Solver::advance` runs on a grid of steps dt whatever the
    /// durations asked for (module `clock`).
    pub dt: f64,
    /// Intermediate density source of the PPE (D6).
    pub density: DensityOption,
    /// PPE blend factor alpha of D7 (weight of the density term).
    pub alpha: f64,
    /// Laplacian regularisation eta / h (D4).
    pub eta_h: f64,
    /// Free-surface threshold: rho_f < this * rho0 gives P = 0 (D9).
    pub free_surface: f64,
    /// CFL number of the stability guard: a step stops with an error when dt > cfl * h / u_max.
    pub cfl: f64,
    /// Which estimate is reported as Fx, Fz (D13).
    pub force: ForceMethod,
    /// The pressure step: explicit (thesis, default) or converged.
    pub pressure: PressureScheme,
    /// Options of the converged pressure step.
    pub converged: ConvergedOptions,
}

impl Default for Numerics {
    fn default() -> Self {
        Self {
            preset: None,
            dp: 0.007,
            h_dp: 1.4,
            dt: 5.0e-4,
            density: DensityOption::Continuity,
            alpha: 0.01,
            eta_h: 0.001,
            free_surface: 0.9,
            cfl: 0.1,
            force: ForceMethod::Momentum,
            pressure: PressureScheme::Explicit,
            converged: ConvergedOptions::default(),
        }
    }
}

/// Wall particles (D11).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Walls {
    /// Number of layers of wall particles (≥ 3 so the kernel support 2h is covered).
    pub layers: usize,
}

impl Default for Walls {
    fn default() -> Self {
        Self { layers: 3 }
    }
}

/// Particle containment measures (D15, thesis chapter 4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Containment {
    /// Support of the wall-velocity Shepard interpolation in q = r/h (2.0 = full kernel; 1.0 = Muta).
    pub wall_velocity_q: f64,
    /// Reflect fluid particles found outside the tank back inside (mirror position, reverse normal velocity).
    pub reflection: bool,
    /// Buffer zone: skip fluid–wall pressure pairs whose fluid particle moves away from the wall.
    pub buffer_zone: bool,
}

impl Default for Containment {
    fn default() -> Self {
        Self {
            wall_velocity_q: 1.0,
            reflection: true,
            buffer_zone: false,
        }
    }
}

/// One damping screen (D12).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Screen {
    /// Position as a fraction of the tank length L (0 < x < 1).
    pub x: f64,
    /// Pressure-loss coefficient Cl.
    pub cl: f64,
    /// Added-mass (inertia) coefficient Cm.
    pub cm: f64,
    /// Added-mass area per unit height A_s (m): screen thickness × solidity; 0 for slat screens.
    pub area: f64,
}

impl Default for Screen {
    fn default() -> Self {
        Self {
            x: 0.5,
            cl: 2.16,
            cm: 0.0,
            area: 0.0,
        }
    }
}

/// Options shared by all screens (D12).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScreenOptions {
    /// Screen smoothing length over the fluid smoothing length, h_s / h.
    pub h_factor: f64,
    /// Shepard-normalise the interpolated screen velocity (docs/model.md#d12-damping-screens).
    pub shepard: bool,
}

impl Default for ScreenOptions {
    fn default() -> Self {
        Self {
            h_factor: 3.0,
            shepard: false,
        }
    }
}

/// Wave-height probes (D14).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Probes {
    /// Probe positions as fractions of L.
    pub x: Vec<f64>,
}

impl Default for Probes {
    fn default() -> Self {
        Self {
            x: vec![0.05, 0.5, 0.95],
        }
    }
}

/// A time signal for a standalone run (`tld run`). Accelerations in m/s2, displacements in m.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Signal {
    /// Identically zero.
    #[default]
    Zero,
    /// Acceleration a(t) = amplitude sin(2 pi f t).
    SineAcceleration {
        /// Acceleration amplitude (m/s2).
        amplitude: f64,
        /// Frequency f (Hz).
        frequency: f64,
    },
    /// Base displacement X(t) = x0 sin(w t + phase); the tank acceleration is
    /// -x0 w^2 sin(w t + phase). The liquid starts at rest in the tank frame (the initial base
    /// velocity x0 w cos(phase) is a rigid translation). `phase_deg = 90` is X = x0 cos(w t), a
    /// base released from rest at X = x0, whose acceleration jumps to -x0 w^2 at t = 0.
    SineDisplacement {
        /// Displacement amplitude X0 (m).
        x0: f64,
        /// Frequency f (Hz).
        frequency: f64,
        /// Phase of the displacement at t = 0, degrees (default 0).
        #[serde(default, skip_serializing_if = "is_zero")]
        phase_deg: f64,
    },
    /// A half-sine acceleration pulse of the given amplitude and duration, starting at t = 0.
    Pulse {
        /// Peak acceleration (m/s2).
        amplitude: f64,
        /// Pulse duration (s).
        duration: f64,
    },
    /// A table of (t, a) read from a CSV file with two columns; linear interpolation, zero outside.
    Csv {
        /// Path of the CSV file (header lines starting with '#' or non-numeric are skipped).
        path: String,
    },
}

/// Base excitation of a standalone run: absolute accelerations of the tank (ax along L, az up).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Excitation {
    /// Horizontal acceleration signal ax(t).
    pub ax: Signal,
    /// Vertical acceleration signal az(t) (up positive, gravity excluded).
    pub az: Signal,
    /// Simulated duration of `tld run` (s).
    pub duration: f64,
}

/// Whether an optional scene value is at its default 0 (left out when a scene is written).
fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// Smallest accepted internal step `numerics.dt` (s). No scene needs a shorter one: the stable
/// steps of a 1 mm deep tank at dp = 10 µm are 1.4e-5 s (wave) and 2.5e-5 s (viscous), ten
/// thousand times longer. At 1e-9 s a simulated second is already 1e9 internal steps, so the cost
/// bound of one FMU doStep (1e9 particle-steps) limits even the smallest scene (32 fluid
/// particles) to doSteps of 0.03 s, and the step count of any doStep shorter than 1.8e10 s fits
/// its 64-bit counter.
pub const MIN_DT: f64 = 1e-9;

/// Longest accepted settling time `initial.settle` (s).
pub const MAX_SETTLE: f64 = 60.0;

/// Settling time of the equilibrium start of the explicit scheme when `initial.settle` is not
/// given (s). The arrangement keeps rearranging for seconds (T3: particles still move 0.6 dp per
/// 0.5 s of settling at 3 s); with the volume hold during the settle, the shortest measured to
/// leave the liquid at rest afterwards in every rounding of each scene: the V1 tank at
/// h/dp = 1.2 (no particle moves more than 0.5 dp over 10 s: after 3 s 0.09–1.0 dp, after 5 s
/// 0.012–0.074 dp, after 8 s 0.006–0.024 dp over eight roundings) and the probes of T3 with
/// screens within 0.05 dp at rest at dp 7 and 14 mm (after 5 s 0.026–0.033 dp at 7 mm but
/// 0.024–0.065 dp at 14 mm, after 8 s 0.014–0.029 dp at 14 mm over five roundings)
/// (docs/investigations/rest-noise.md).
pub const DEFAULT_SETTLE: f64 = 8.0;

/// Settling time of the equilibrium start of the converged pressure scheme when `initial.settle`
/// is not given (s). Measured on T3 with screens at the `accurate` preset: after 3 s the
/// arrangement still relaxes (kinetic energy 2.7e-4 J at rest, single probes jitter to 0.053 dp
/// over the next 10 s); after 6 s 2e-5 J and 0.007 dp. At its 4x step that is 3/16 of the
/// steps of the explicit scheme's 8 s.
pub const DEFAULT_SETTLE_CONVERGED: f64 = 6.0;

/// Resource bounds of a scene, checked by [`Scene::validate`] before anything is allocated, so
/// that no scene can exhaust a host's memory or keep it busy for hours at initialisation
/// (docs/fmu.md, "Resource bounds"). The memory figures are measured (`memory_per_particle`
/// test of `solver/tests/resources.rs`).
pub mod bounds {
    /// Fluid particles: at most one million (about 2.4 GB of solver memory).
    pub const FLUID_PARTICLES: f64 = 1.0e6;
    /// Wall particles (lid included): at most one million.
    pub const WALL_PARTICLES: f64 = 1.0e6;
    /// Wall layers: more than 2h/dp <= 4 layers never reach the fluid's kernel support.
    pub const WALL_LAYERS: usize = 8;
    /// Damping screens.
    pub const SCREENS: usize = 32;
    /// Wave-height probes (each read scans the particles near it).
    pub const PROBES: usize = 100;
    /// Cells of the neighbour grid over the simulated domain ([`super::Scene::domain`]): 2^24
    /// (64 MB of cell offsets).
    pub const GRID_CELLS: f64 = 16_777_216.0;
    /// Work of the settling run `initial.settle`: settle / dt steps times the fluid particles, at
    /// most 1e9 particle steps (a few minutes at initialisation).
    pub const SETTLE_PARTICLE_STEPS: f64 = 1.0e9;
    /// Size of a scene's TOML text, from a file or inline: 1 MiB.
    pub const SCENE_BYTES: usize = 1 << 20;
}

/// The region where fluid particles may be (m): the tank interior extended on the sides and
/// below by the wall layers plus two kernel supports (a particle past the wall layers is lost,
/// parked just beyond them, D15), and above by the same margin under a lid, or up to ten times
/// the wall height H over an open tank (spray flies high above a violently shaken open tank:
/// 3.3 H measured at four times a resonant X0/L = 0.05; liquid thrown out farther than that does
/// not come back as sloshing). A particle outside it ends the step with an error; the neighbour
/// grid never extends beyond it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Domain {
    /// Left end (m).
    pub x0: f64,
    /// Right end (m).
    pub x1: f64,
    /// Bottom (m).
    pub z0: f64,
    /// Top (m).
    pub z1: f64,
}

impl Domain {
    /// Whether (x, z) is inside (false for NaN).
    #[inline]
    pub fn contains(&self, x: f64, z: f64) -> bool {
        x >= self.x0 && x <= self.x1 && z >= self.z0 && z <= self.z1
    }

    /// Whether the bounds are finite and ordered.
    pub fn is_valid(&self) -> bool {
        [self.x0, self.x1, self.z0, self.z1]
            .iter()
            .all(|v| v.is_finite())
            && self.x0 < self.x1
            && self.z0 < self.z1
    }
}

impl fmt::Display for Domain {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{:.4} <= x <= {:.4} m, {:.4} <= z <= {:.4} m",
            num(self.x0),
            num(self.x1),
            num(self.z0),
            num(self.z1)
        )
    }
}

/// Initial condition: at rest, flat, hydrostatic (docs/model.md#start-lattice); optionally a
/// dam-break column.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Initial {
    /// Fluid initially only in 0 <= x <= column_length (m), e.g. a dam-break column (V2);
    /// `None` = the whole tank length.
    pub column_length: Option<f64>,
    /// Settling time (s) before t = 0: the start lattice is run at rest with its velocities
    /// damped, then the clock and the velocities are reset, so the run starts from the discrete
    /// equilibrium instead of the square lattice (`crate::start`). Not given: the equilibrium
    /// start of [`DEFAULT_SETTLE`] s when the liquid fills the tank length, none for a dam-break
    /// column (it would collapse); 0 = start from the square lattice.
    pub settle: Option<f64>,
}

impl Initial {
    /// The settling time this initial condition asks for (s) with the pressure scheme
    /// `pressure`, the default resolved.
    pub fn settle_time(&self, pressure: PressureScheme) -> f64 {
        match (self.settle, self.column_length, pressure) {
            (Some(t), _, _) => t,
            (None, None, PressureScheme::Explicit) => DEFAULT_SETTLE,
            (None, None, PressureScheme::Converged) => DEFAULT_SETTLE_CONVERGED,
            (None, Some(_), _) => 0.0,
        }
    }
}

/// A complete scene. All sections are optional in TOML.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Scene {
    /// Tank geometry.
    pub tank: Tank,
    /// Liquid properties.
    pub liquid: Liquid,
    /// Numerical parameters.
    pub numerics: Numerics,
    /// Wall particles.
    pub walls: Walls,
    /// Containment measures.
    pub containment: Containment,
    /// Damping screens (none by default in a scene file; the FMU's default is "0.4,0.6").
    pub screens: Vec<Screen>,
    /// Options common to all screens.
    pub screen_options: ScreenOptions,
    /// Wave-height probes.
    pub probes: Probes,
    /// Excitation for standalone runs (ignored by the FMU, whose inputs are ax, az).
    pub excitation: Excitation,
    /// Initial condition.
    pub initial: Initial,
}

/// One problem found in a scene: the field and the reason.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneProblem {
    /// Dotted field name, e.g. `tank.depth` or `screens[1].x`.
    pub field: String,
    /// Why the value is rejected.
    pub reason: String,
}

/// Every problem found in a scene at once.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneErrors(pub Vec<SceneProblem>);

impl fmt::Display for SceneErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "invalid scene ({} problem{}):",
            self.0.len(),
            if self.0.len() == 1 { "" } else { "s" }
        )?;
        for p in &self.0 {
            write!(f, "\n  {}: {}", p.field, p.reason)?;
        }
        Ok(())
    }
}

impl std::error::Error for SceneErrors {}

/// A named accuracy/cost preset: particle spacing, time step and pressure scheme.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Preset {
    /// Preset name.
    pub name: &'static str,
    /// Particle spacing (m).
    pub dp: f64,
    /// Time step (s).
    pub dt: f64,
    /// Pressure step.
    pub pressure: PressureScheme,
    /// CFL number of the time-step guard, when the preset sets it (else `numerics.cfl`).
    pub cfl: Option<f64>,
    /// Intermediate density source (D6), when the preset sets it (else `numerics.density`).
    pub density: Option<DensityOption>,
}

/// The named presets (docs/accuracy-cost.md#presets), with their measured cost and error;
/// `accurate` is the converged pressure scheme (`crate::ppe`) at the standard dp and a 4x step.
pub const PRESETS: [Preset; 4] = [
    Preset {
        name: "draft",
        dp: 0.010,
        dt: 1.0e-3,
        pressure: PressureScheme::Explicit,
        cfl: None,
        density: None,
    },
    Preset {
        name: "standard",
        dp: 0.007,
        dt: 5.0e-4,
        pressure: PressureScheme::Explicit,
        cfl: None,
        density: None,
    },
    Preset {
        name: "fine",
        dp: 0.005,
        dt: 5.0e-4,
        pressure: PressureScheme::Explicit,
        cfl: None,
        density: None,
    },
    Preset {
        name: "accurate",
        dp: 0.007,
        dt: 2.0e-3,
        pressure: PressureScheme::Converged,
        cfl: Some(ACCURATE_CFL),
        density: Some(DensityOption::Summation),
    },
];

/// CFL number of the `accurate` preset's time-step guard: the converged projection holds a
/// resonant T3 run (X0/L = 0.01, 20 s) at dt = 4 ms (measured), so its 2 ms step is guarded at
/// 2.5 times the explicit scheme's 0.1. The preset also takes the summation density (D6): with the
/// continuity density the 2 ms step lets the held-tilt surface rise by 2–5 % of the tilt.
pub const ACCURATE_CFL: f64 = 0.25;

/// The preset names, for messages.
fn preset_names() -> String {
    PRESETS.map(|p| p.name).join(", ")
}

/// The a-priori limits of the time step of a scene (s).
struct StepLimits {
    /// `cfl h / sqrt(g depth)`: the long-wave speed is the velocity scale every sloshing case
    /// reaches.
    wave: Option<f64>,
    /// The long-wave speed `sqrt(g depth)` (m/s), for messages.
    wave_speed: f64,
    /// `0.125 h^2 / nu`.
    viscous: Option<f64>,
}

/// `x` rounded down to two significant digits: m / 10^k with integers m and k, the double
/// nearest to the decimal, never above `x` (the capped steps of [`Scene::cap_dt`]).
fn two_digits_below(x: f64) -> f64 {
    let scale = 10f64.powi(1 - x.log10().floor() as i32);
    ((x * scale).floor() / scale).min(x)
}

/// Look a preset up by name.
pub fn preset(name: &str) -> Option<Preset> {
    PRESETS.iter().copied().find(|p| p.name == name)
}

/// Rounding draws of a scene ([`Scene::rounding_draw`]): the five offsets, in units in the last
/// place of g, that the tests run a rounding-sensitive figure in.
pub const ROUNDING_DRAWS: [i64; 5] = [0, 1, -1, 2, -2];

impl Scene {
    /// This scene with gravity moved by `k` units in the last place (about 1.8e-15 m/s² per
    /// unit at 9.81): nothing physical changes, every rounding from the first step on does. A
    /// figure's spread over such draws is the part of it a reordering of sums can change
    /// (docs/investigations/rest-noise.md); k = 0 is the scene itself.
    pub fn rounding_draw(&self, k: i64) -> Scene {
        let mut s = self.clone();
        s.liquid.g = f64::from_bits(s.liquid.g.to_bits().wrapping_add_signed(k));
        s
    }

    /// Parse a scene from TOML text (unknown fields are errors). Text longer than
    /// [`bounds::SCENE_BYTES`] is refused; an error quotes at most one line of the text, cut to
    /// 80 characters ([`describe_toml_error`]).
    pub fn from_toml(text: &str) -> Result<Scene, String> {
        if text.len() > bounds::SCENE_BYTES {
            return Err(format!(
                "the scene text is {} bytes, more than the bound of {} bytes (1 MiB)",
                text.len(),
                bounds::SCENE_BYTES
            ));
        }
        toml::from_str(text).map_err(|e| describe_toml_error(text, &e))
    }

    /// Read and parse a scene file: only a regular file (not a FIFO, a device or a directory)
    /// of at most [`bounds::SCENE_BYTES`], UTF-8 text.
    pub fn from_file(path: &std::path::Path) -> Result<Scene, String> {
        let text = read_scene_file(path)
            .map_err(|e| format!("cannot read scene {}: {e}", path.display()))?;
        Scene::from_toml(&text).map_err(|e| format!("scene {}: {e}", path.display()))
    }

    /// Serialise as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("scene serialises")
    }

    /// The hydrostatic tank of validation V1 (thesis §2.3.1): L = 0.2 m, h = 0.2 m, H = 0.4 m,
    /// breadth 1 m, dp = 10 mm, dt = 0.25 ms, at the given h/dp; the liquid at rest.
    pub fn hydrostatic_tank(h_dp: f64) -> Scene {
        let mut s = Scene::default();
        s.tank.length = 0.2;
        s.tank.breadth = 1.0;
        s.tank.depth = 0.2;
        s.tank.height = 0.4;
        s.numerics.dp = 0.01;
        s.numerics.h_dp = h_dp;
        s.numerics.dt = 2.5e-4;
        s
    }

    /// The T3 tank of the thesis with screens at 0.4 L and 0.6 L (Cl = 2.16): the FMU default.
    pub fn t3_with_screens() -> Scene {
        Scene {
            screens: vec![
                Screen {
                    x: 0.4,
                    ..Screen::default()
                },
                Screen {
                    x: 0.6,
                    ..Screen::default()
                },
            ],
            ..Scene::default()
        }
    }

    /// The warning for screens whose added-mass coefficient has no effect: the added-mass force
    /// `Cm ρ0 A_s a_s` (docs/model.md, D12) vanishes with the area A_s (`screens[].area`, 0 by
    /// default), so a Cm != 0 with area = 0 changes nothing. `None` when every Cm acts.
    pub fn added_mass_without_area(&self) -> Option<String> {
        let idle: Vec<String> = (self.screens.iter().enumerate())
            .filter(|(_, s)| s.cm != 0.0 && s.area == 0.0)
            .map(|(i, s)| format!("screens[{i}] (cm = {})", num(s.cm)))
            .collect();
        (!idle.is_empty()).then(|| {
            format!(
                "Cm has no effect on {}: the added-mass force Cm rho A a needs the screen's area \
                 > 0 (scene field screens[].area, 0 by default; set it in the scene)",
                idle.join(", ")
            )
        })
    }

    /// Apply `numerics.preset` (if any) to dp, dt and the pressure scheme; a preset's dt is the
    /// largest step it takes, capped at the tank's stable step ([`Scene::cap_dt`]).
    pub fn resolved(&self) -> Result<Scene, SceneErrors> {
        self.resolved_noting().map(|(s, _)| s)
    }

    /// [`Scene::resolved`], with the note of a preset's dt capped at the stable step (for the
    /// log).
    pub fn resolved_noting(&self) -> Result<(Scene, Option<String>), SceneErrors> {
        let mut s = self.clone();
        let mut note = None;
        if let Some(name) = &self.numerics.preset {
            match preset(name) {
                Some(p) => {
                    s.numerics.dp = p.dp;
                    s.numerics.dt = p.dt;
                    s.numerics.pressure = p.pressure;
                    if let Some(cfl) = p.cfl {
                        s.numerics.cfl = cfl;
                    }
                    if let Some(density) = p.density {
                        s.numerics.density = density;
                    }
                    note = s.cap_dt(&format!("the '{name}' preset's dt"));
                }
                None => {
                    return Err(SceneErrors(vec![SceneProblem {
                        field: "numerics.preset".into(),
                        reason: format!("unknown preset '{name}' (known: {})", preset_names()),
                    }]))
                }
            }
        }
        Ok((s, note))
    }

    /// The a-priori limits of the time step (docs/model.md#time-step), each `None` where its
    /// inputs are not positive (validation reports those).
    fn step_limits(&self) -> StepLimits {
        let h = self.smoothing_length();
        let (g, depth, cfl, nu) = (
            self.liquid.g,
            self.tank.depth,
            self.numerics.cfl,
            self.liquid.nu,
        );
        let positive = |x: f64| x.is_finite() && x > 0.0;
        let wave_speed = (g * depth).sqrt();
        StepLimits {
            wave: (positive(h) && positive(g) && positive(depth) && positive(cfl))
                .then(|| cfl * h / wave_speed),
            wave_speed,
            viscous: (positive(h) && positive(nu)).then(|| 0.125 * h * h / nu),
        }
    }

    /// The largest stable step of the scene (s): `min(cfl h / sqrt(g depth), 0.125 h^2 / nu)`
    /// (the D-step limits with the long-wave speed as the velocity scale every sloshing case
    /// reaches, and the viscous limit); `None` when the wave limit's inputs are not positive.
    pub fn stable_dt(&self) -> Option<f64> {
        self.binding_step_limit().map(|(limit, _)| limit)
    }

    /// [`Scene::stable_dt`] and the rule that sets it, for messages.
    fn binding_step_limit(&self) -> Option<(f64, &'static str)> {
        let l = self.step_limits();
        let wave = l.wave?;
        Some(match l.viscous {
            Some(v) if v < wave => (v, "0.125 (smoothing length)^2 / nu"),
            _ => (wave, "cfl * (smoothing length) / sqrt(g * tank.depth)"),
        })
    }

    /// Cap `numerics.dt` at the stable step ([`Scene::stable_dt`], rounded down to two
    /// significant digits) when it exceeds it: for a dt the scene did not choose itself (a
    /// preset's, the FMU's default). Returns the note for the log, naming `what` was capped;
    /// `None` when dt already fits (or the scene is invalid, which validation reports).
    pub fn cap_dt(&mut self, what: &str) -> Option<String> {
        let (limit, rule) = self.binding_step_limit()?;
        let dt = self.numerics.dt;
        if !(dt.is_finite() && dt > limit) {
            return None;
        }
        let capped = two_digits_below(limit);
        self.numerics.dt = capped;
        Some(format!(
            "{what} = {dt} s exceeds the stable step of this tank ({rule} = {limit:.3e} s); the step is {capped:.2e} s",
            dt = num(dt)
        ))
    }

    /// The step of the settling run of the equilibrium start (s): `numerics.dt`, except for the
    /// default settle (`initial.settle` not given) when its `settle / dt` steps would exceed the
    /// work bound [`bounds::SETTLE_PARTICLE_STEPS`] while the stable step ([`Scene::stable_dt`],
    /// rounded down to two digits) is longer: then the liquid at rest settles at the stable
    /// step (a host's tiny `dt` does not make the start refuse; the run itself steps at dt).
    pub fn settle_dt(&self) -> f64 {
        let n = &self.numerics;
        let settle = self.initial.settle_time(n.pressure);
        if self.initial.settle.is_some() || !(settle > 0.0 && n.dt > 0.0) {
            return n.dt;
        }
        let work = (settle / n.dt).round() * crate::lattice::Dims::of(self).n_fluid();
        match self.stable_dt().map(two_digits_below) {
            Some(stable) if work > bounds::SETTLE_PARTICLE_STEPS && stable > n.dt => stable,
            _ => n.dt,
        }
    }

    /// Smoothing length h = h_dp * dp (m).
    pub fn smoothing_length(&self) -> f64 {
        self.numerics.h_dp * self.numerics.dp
    }

    /// The simulated domain ([`Domain`]): the tank plus a margin of the wall layers and two
    /// kernel supports, layers dp + 4h, on the sides and below (and above a lid); an open tank
    /// extends to 10 H + that margin.
    pub fn domain(&self) -> Domain {
        let t = &self.tank;
        let m = self.walls.layers as f64 * self.numerics.dp + 4.0 * self.smoothing_length();
        let top = if t.ceiling { t.height } else { 10.0 * t.height };
        Domain {
            x0: -m,
            x1: t.length + m,
            z0: -m,
            z1: top + m,
        }
    }

    /// Resource bounds ([`bounds`]): problems of a scene whose other fields are valid (the
    /// sizes are computed in f64, so no value overflows).
    fn check_resources(&self, bad: &mut impl FnMut(&str, String)) {
        let (t, n) = (&self.tank, &self.numerics);
        let layers = self.walls.layers;
        if layers > bounds::WALL_LAYERS {
            bad(
                "walls.layers",
                format!(
                    "{layers} layers exceed the bound of {}: layers beyond 2h/dp <= 4 never reach \
                     the fluid and only cost memory",
                    bounds::WALL_LAYERS
                ),
            );
        }
        if self.screens.len() > bounds::SCREENS {
            bad(
                "screens",
                format!(
                    "{} screens exceed the bound of {}",
                    self.screens.len(),
                    bounds::SCREENS
                ),
            );
        }
        if self.probes.x.len() > bounds::PROBES {
            bad(
                "probes.x",
                format!(
                    "{} probes exceed the bound of {} (every read of the wave heights scans the \
                     particles near each probe)",
                    self.probes.x.len(),
                    bounds::PROBES
                ),
            );
        }
        let positive = |x: f64| x.is_finite() && x > 0.0;
        let sizes_known = [t.length, t.depth, t.height, n.dp, n.h_dp, n.dt]
            .into_iter()
            .all(positive)
            && layers <= bounds::WALL_LAYERS;
        if !sizes_known {
            return;
        }
        let d = crate::lattice::Dims::of(self);
        let tank = format!(
            "tank.length = {} m, tank.depth = {} m, tank.height = {} m at numerics.dp = {} m",
            num(t.length),
            num(t.depth),
            num(t.height),
            num(n.dp)
        );
        if d.n_fluid() > bounds::FLUID_PARTICLES {
            bad(
                "numerics.dp",
                format!(
                    "{tank} give {} x {} = {:.4e} fluid particles, more than the bound of {:.0e} \
                     (about {:.1} GB of memory): use a coarser dp or a smaller tank",
                    num(d.nfx),
                    num(d.nz),
                    d.n_fluid(),
                    bounds::FLUID_PARTICLES,
                    num(d.n_fluid() * crate::memory::BYTES_PER_FLUID as f64 / 1e9)
                ),
            );
        }
        if d.n_wall() > bounds::WALL_PARTICLES {
            bad(
                "numerics.dp",
                format!(
                    "{tank} and {layers} wall layers give {:.4e} wall particles, more than the \
                     bound of {:.0e}: use a coarser dp or a lower tank",
                    d.n_wall(),
                    bounds::WALL_PARTICLES
                ),
            );
        }
        let dom = self.domain();
        let cs = crate::neighbours::cell_size(self.smoothing_length());
        let cells = ((dom.x1 - dom.x0) / cs + 4.0) * ((dom.z1 - dom.z0) / cs + 4.0);
        if cells > bounds::GRID_CELLS {
            bad(
                "numerics.dp",
                format!(
                    "the neighbour grid over the simulated domain ({dom}) needs {cells:.4e} cells \
                     of {cs:.3e} m, more than the bound of {} (2^24): use a coarser dp or a \
                     smaller tank",
                    bounds::GRID_CELLS
                ),
            );
        }
        let settle = self.initial.settle_time(n.pressure);
        if settle.is_finite() && settle > 0.0 {
            let dt = self.settle_dt();
            let work = (settle / dt).round() * d.n_fluid();
            if work > bounds::SETTLE_PARTICLE_STEPS {
                bad(
                    "initial.settle",
                    format!(
                        "settling {} s at dt = {} s is {} steps of {} fluid particles = \
                         {work:.3e} particle steps, more than the bound of {:.0e} (minutes of \
                         initialisation){}: settle for less time or at a coarser dp",
                        num(settle),
                        num(dt),
                        num((settle / dt).round()),
                        num(d.n_fluid()),
                        bounds::SETTLE_PARTICLE_STEPS,
                        if self.initial.settle.is_none() {
                            " (the default equilibrium start; initial.settle = 0 starts from \
                             the lattice)"
                        } else {
                            ""
                        }
                    ),
                );
            }
        }
    }

    /// Check every field; returns all problems at once.
    pub fn validate(&self) -> Result<(), SceneErrors> {
        let mut v = Vec::new();
        let mut bad = |field: &str, reason: String| {
            v.push(SceneProblem {
                field: field.into(),
                reason,
            })
        };
        let positive = |x: f64| x.is_finite() && x > 0.0;
        let t = &self.tank;
        for (name, val) in [
            ("tank.length", t.length),
            ("tank.breadth", t.breadth),
            ("tank.depth", t.depth),
            ("tank.height", t.height),
            ("liquid.rho", self.liquid.rho),
            ("numerics.dp", self.numerics.dp),
            ("numerics.h_dp", self.numerics.h_dp),
            ("numerics.dt", self.numerics.dt),
            ("numerics.cfl", self.numerics.cfl),
        ] {
            if !positive(val) {
                bad(
                    name,
                    format!("must be a finite number > 0, got {}", num(val)),
                );
            }
        }
        if positive(self.numerics.dt) && self.numerics.dt < MIN_DT {
            bad(
                "numerics.dt",
                format!(
                    "dt = {} s is below the smallest internal step {} s (a simulated second \
                     would be more than 1e9 internal steps)",
                    num(self.numerics.dt),
                    num(MIN_DT)
                ),
            );
        }
        if !(self.liquid.nu.is_finite() && self.liquid.nu >= 0.0) {
            bad(
                "liquid.nu",
                format!("must be finite and >= 0, got {}", num(self.liquid.nu)),
            );
        }
        if !(self.liquid.g.is_finite() && self.liquid.g >= 0.0) {
            bad(
                "liquid.g",
                format!("must be finite and >= 0, got {}", num(self.liquid.g)),
            );
        }
        if let Some(name) = &self.numerics.preset {
            if preset(name).is_none() {
                bad(
                    "numerics.preset",
                    format!("unknown preset '{name}' (known: {})", preset_names()),
                );
            }
        }
        if positive(t.depth) && positive(t.height) {
            if t.ceiling && t.depth >= t.height {
                bad(
                    "tank.depth",
                    format!(
                        "depth {} m must be below the lid at tank.height = {} m",
                        num(t.depth),
                        num(t.height)
                    ),
                );
            } else if t.depth > t.height {
                bad(
                    "tank.depth",
                    format!(
                        "depth {} m exceeds the wall height tank.height = {} m",
                        num(t.depth),
                        num(t.height)
                    ),
                );
            }
        }
        let dp = self.numerics.dp;
        if positive(dp) && positive(t.depth) && dp > t.depth / 4.0 {
            bad("numerics.dp", format!("dp = {} m is too coarse for the depth {} m: need dp <= h/4 (at least 4 layers)", num(dp), num(t.depth)));
        }
        if positive(dp) && positive(t.length) && dp > t.length / 8.0 {
            bad(
                "numerics.dp",
                format!(
                    "dp = {} m is too coarse for the length {} m: need dp <= L/8",
                    num(dp),
                    num(t.length)
                ),
            );
        }
        if positive(dp)
            && t.ceiling
            && positive(t.height)
            && positive(t.depth)
            && t.height - t.depth < dp
        {
            bad(
                "tank.height",
                format!(
                    "freeboard H - h = {} m is less than one particle spacing dp = {} m",
                    num(t.height - t.depth),
                    num(dp)
                ),
            );
        }
        let hdp = self.numerics.h_dp;
        if positive(hdp) && !(1.0..=2.0).contains(&hdp) {
            bad(
                "numerics.h_dp",
                format!("h/dp = {} outside the supported range [1.0, 2.0]", num(hdp)),
            );
        }
        if self.walls.layers < 3 {
            bad(
                "walls.layers",
                format!(
                    "need at least 3 wall layers to cover the kernel support, got {}",
                    self.walls.layers
                ),
            );
        }
        if positive(hdp) && self.walls.layers >= 3 && (self.walls.layers as f64) < 2.0 * hdp {
            bad(
                "walls.layers",
                format!(
                    "{} layers do not cover the kernel support 2h = {:.2} dp",
                    self.walls.layers,
                    2.0 * hdp
                ),
            );
        }
        let n = &self.numerics;
        if !(n.alpha.is_finite() && (0.0..=1.0).contains(&n.alpha)) {
            bad(
                "numerics.alpha",
                format!("must be in [0, 1], got {}", num(n.alpha)),
            );
        }
        if !(n.eta_h.is_finite() && n.eta_h > 0.0 && n.eta_h < 1.0) {
            bad(
                "numerics.eta_h",
                format!("must be in (0, 1), got {}", num(n.eta_h)),
            );
        }
        if !(n.free_surface.is_finite() && n.free_surface > 0.0 && n.free_surface < 1.0) {
            bad(
                "numerics.free_surface",
                format!("must be in (0, 1), got {}", num(n.free_surface)),
            );
        }
        let cv = &n.converged;
        if !(cv.tolerance.is_finite() && cv.tolerance > 0.0 && cv.tolerance < 1.0) {
            bad(
                "numerics.converged.tolerance",
                format!("must be in (0, 1), got {}", num(cv.tolerance)),
            );
        }
        if !(1..=MAX_PPE_ITERATIONS).contains(&cv.max_iterations) {
            bad(
                "numerics.converged.max_iterations",
                format!(
                    "must be in [1, {MAX_PPE_ITERATIONS}], got {}",
                    cv.max_iterations
                ),
            );
        }
        if !(cv.shifting.is_finite() && (0.0..=MAX_SHIFTING).contains(&cv.shifting)) {
            bad(
                "numerics.converged.shifting",
                format!("must be in [0, {MAX_SHIFTING}], got {}", num(cv.shifting)),
            );
        }
        if !(cv.density_blend.is_finite() && (0.0..=1.0).contains(&cv.density_blend)) {
            bad(
                "numerics.converged.density_blend",
                format!("must be in [0, 1], got {}", num(cv.density_blend)),
            );
        }
        let (h, limits) = (self.smoothing_length(), self.step_limits());
        match limits.viscous {
            Some(limit) if positive(n.dt) && n.dt > limit => bad(
                "numerics.dt",
                format!(
                    "dt = {} s exceeds the viscous limit 0.125 (smoothing length)^2 / nu = 0.125 * ({:.4} m)^2 / {} m2/s = {:.3e} s",
                    num(n.dt),
                    num(h),
                    num(self.liquid.nu),
                    limit
                ),
            ),
            _ => {}
        }
        match limits.wave {
            Some(limit) if positive(n.dt) && n.dt > limit => bad(
                "numerics.dt",
                format!(
                    "dt = {} s exceeds the stability limit cfl * (smoothing length) / sqrt(g * tank.depth) = {} * {:.4} m / {:.3} m/s = {:.3e} s",
                    num(n.dt),
                    num(n.cfl),
                    num(h),
                    num(limits.wave_speed),
                    limit
                ),
            ),
            _ => {}
        }
        let q = self.containment.wall_velocity_q;
        if !(q.is_finite() && q > 0.0 && q <= 2.0) {
            bad(
                "containment.wall_velocity_q",
                format!("must be in (0, 2], got {}", num(q)),
            );
        }
        for (i, s) in self.screens.iter().enumerate() {
            if !(s.x.is_finite() && s.x > 0.0 && s.x < 1.0) {
                bad(
                    &format!("screens[{i}].x"),
                    format!(
                        "screen at {} L is outside the tank (need 0 < x < 1)",
                        num(s.x)
                    ),
                );
            }
            if !(s.cl.is_finite() && s.cl >= 0.0) {
                bad(
                    &format!("screens[{i}].cl"),
                    format!("must be finite and >= 0, got {}", num(s.cl)),
                );
            }
            if !(s.cm.is_finite() && s.cm >= 0.0) {
                bad(
                    &format!("screens[{i}].cm"),
                    format!("must be finite and >= 0, got {}", num(s.cm)),
                );
            }
            if !(s.area.is_finite() && s.area >= 0.0) {
                bad(
                    &format!("screens[{i}].area"),
                    format!("must be finite and >= 0, got {}", num(s.area)),
                );
            }
        }
        for (i, s) in self.screens.iter().enumerate() {
            let gap = MIN_SCREEN_GAP_DP * self.numerics.dp;
            let (left, right) = (s.x * t.length, (1.0 - s.x) * t.length);
            if s.x > 0.0 && s.x < 1.0 && gap > 0.0 && left.min(right) < gap {
                let (wall, distance) = if left < right {
                    ("left", left)
                } else {
                    ("right", right)
                };
                bad(
                    &format!("screens[{i}].x"),
                    format!(
                        "screen at {} L is {distance:.3e} m from the {wall} wall, within one \
                         particle spacing dp = {} m: the particles cannot resolve the flow \
                         between the screen and the wall",
                        num(s.x),
                        num(self.numerics.dp)
                    ),
                );
            }
            let near = self.screens[..i]
                .iter()
                .position(|o| ((o.x - s.x) * t.length).abs() < gap);
            if let (Some(j), true) = (near, s.x.is_finite() && gap > 0.0) {
                bad(
                    &format!("screens[{i}].x"),
                    format!(
                        "screen at {} L is within one particle spacing dp = {} m of screens[{j}] \
                         at {} L: the particles cannot resolve two screens there (a duplicate \
                         would silently double the loss); give one screen with the summed loss \
                         coefficient",
                        num(s.x),
                        num(self.numerics.dp),
                        num(self.screens[j].x)
                    ),
                );
            }
        }
        let hf = self.screen_options.h_factor;
        if !(hf.is_finite() && hf >= 1.0) {
            bad(
                "screen_options.h_factor",
                format!("must be >= 1, got {}", num(hf)),
            );
        }
        for (i, x) in self.probes.x.iter().enumerate() {
            if !(x.is_finite() && (0.0..=1.0).contains(x)) {
                bad(
                    &format!("probes.x[{i}]"),
                    format!(
                        "probe at {} L is outside the tank (need 0 <= x <= 1)",
                        num(*x)
                    ),
                );
            }
        }
        if let Some(c) = self.initial.column_length {
            if !(c.is_finite() && c > 0.0 && c <= t.length) {
                bad(
                    "initial.column_length",
                    format!(
                        "must be in (0, tank.length = {}], got {}",
                        num(t.length),
                        num(c)
                    ),
                );
            } else if positive(dp) && c < 2.0 * dp {
                bad(
                    "initial.column_length",
                    format!("column {} m is narrower than two particle spacings", num(c)),
                );
            }
        }
        let settle = self.initial.settle_time(self.numerics.pressure);
        if !(settle.is_finite() && (0.0..=MAX_SETTLE).contains(&settle)) {
            bad(
                "initial.settle",
                format!(
                    "settling time must be in [0, {MAX_SETTLE}] s, got {}",
                    num(settle)
                ),
            );
        }
        if !(self.excitation.duration.is_finite() && self.excitation.duration >= 0.0) {
            bad(
                "excitation.duration",
                format!(
                    "must be finite and >= 0, got {}",
                    num(self.excitation.duration)
                ),
            );
        }
        for (name, sig) in [
            ("excitation.ax", &self.excitation.ax),
            ("excitation.az", &self.excitation.az),
        ] {
            if let Err(reason) = sig.check() {
                bad(name, reason);
            }
        }
        self.check_resources(&mut bad);
        if v.is_empty() {
            Ok(())
        } else {
            Err(SceneErrors(v))
        }
    }
}

/// The content of a scene file, refusing anything but a regular file of at most
/// [`bounds::SCENE_BYTES`] of UTF-8 text (the type is checked before the file is opened, so a
/// FIFO is never opened, and again on the open file; the read stops past the bound, so a file
/// that grows or reports no size, such as those of /proc, cannot make it longer).
fn read_scene_file(path: &std::path::Path) -> Result<String, String> {
    use std::io::Read;
    let cap = bounds::SCENE_BYTES;
    let regular = |m: &std::fs::Metadata| {
        if !m.is_file() {
            Err("not a regular file (a scene is a TOML file)".to_string())
        } else if m.len() > cap as u64 {
            Err(format!(
                "the file is {} bytes, more than the bound of {cap} bytes (1 MiB)",
                m.len()
            ))
        } else {
            Ok(())
        }
    };
    regular(&std::fs::metadata(path).map_err(|e| e.to_string())?)?;
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    regular(&file.metadata().map_err(|e| e.to_string())?)?;
    let mut bytes = Vec::new();
    file.take(cap as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| e.to_string())?;
    if bytes.len() > cap {
        return Err(format!(
            "the file is longer than the bound of {cap} bytes (1 MiB)"
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        format!(
            "not UTF-8 text (invalid byte at offset {}): a scene is a TOML file",
            e.utf8_error().valid_up_to()
        )
    })
}

/// A TOML error as `line L, column C: message`, quoting the offending line cut to 80
/// characters: never more of the text than that one line (a file that is no scene, say a
/// system file, is not copied into a log).
pub fn describe_toml_error(text: &str, e: &toml::de::Error) -> String {
    // the message's first line, cut (a message may quote a value of the text, even a
    // multi-line string)
    let first = e.message().trim().lines().next().unwrap_or("");
    let mut message: String = first.chars().take(160).collect();
    if message.len() < first.len() {
        message.push('…');
    }
    let Some(span) = e.span() else {
        return message;
    };
    let mut start = span.start.min(text.len());
    while !text.is_char_boundary(start) {
        start -= 1;
    }
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[start..].find('\n').map_or(text.len(), |i| start + i);
    let line_no = text[..start].matches('\n').count() + 1;
    let column = text[line_start..start].chars().count() + 1;
    let line = text[line_start..line_end].trim_end_matches('\r');
    let mut quoted: String = line.chars().take(80).collect();
    if quoted.len() < line.len() {
        quoted.push('…');
    }
    format!("line {line_no}, column {column}: {message} (the line reads: {quoted:?})")
}

/// Minimum distance between two screens, and between a screen and an end wall, in particle
/// spacings dp: the particles cannot resolve two screens closer than one spacing (they would act
/// as one screen with the summed loss), nor the flow between a screen and a wall closer than that.
const MIN_SCREEN_GAP_DP: f64 = 1.0;

impl Signal {
    fn check(&self) -> Result<(), String> {
        let fin = |x: f64, n: &str| {
            if x.is_finite() {
                Ok(())
            } else {
                Err(format!("{n} must be finite, got {x}"))
            }
        };
        match self {
            Signal::Zero | Signal::Csv { .. } => Ok(()),
            Signal::SineAcceleration {
                amplitude,
                frequency,
            } => {
                fin(*amplitude, "amplitude")?;
                fin(*frequency, "frequency")
            }
            Signal::SineDisplacement {
                x0,
                frequency,
                phase_deg,
            } => {
                fin(*x0, "x0")?;
                fin(*frequency, "frequency")?;
                fin(*phase_deg, "phase_deg")
            }
            Signal::Pulse {
                amplitude,
                duration,
            } => {
                fin(*amplitude, "amplitude")?;
                if duration.is_finite() && *duration > 0.0 {
                    Ok(())
                } else {
                    Err(format!("pulse duration must be > 0, got {duration}"))
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Cm != 0 on a screen of area 0 has no effect (the added-mass force is Cm rho A a): the
    /// warning names the screens; with an area, or with Cm = 0, there is none.
    #[test]
    fn cm_without_an_area_is_reported() {
        let mut sc = Scene::t3_with_screens();
        assert_eq!(sc.added_mass_without_area(), None);
        sc.screens[1].cm = 1.5;
        let note = sc.added_mass_without_area().unwrap();
        assert!(
            note.contains("screens[1] (cm = 1.5)") && !note.contains("screens[0]"),
            "{note}"
        );
        assert!(note.contains("area"), "{note}");
        sc.screens[1].area = 0.01;
        assert_eq!(sc.added_mass_without_area(), None);
    }

    #[test]
    fn empty_toml_is_t3() {
        let s = Scene::from_toml("").unwrap();
        assert_eq!(s, Scene::default());
        s.validate().unwrap();
    }

    #[test]
    fn validation_reports_every_problem() {
        let mut s = Scene::default();
        s.tank.ceiling = true;
        s.tank.depth = 0.5;
        s.numerics.dp = -1.0;
        s.screens.push(Screen {
            x: 1.5,
            ..Screen::default()
        });
        s.probes.x.push(2.0);
        s.initial.settle = Some(f64::NAN);
        let e = s.validate().unwrap_err();
        let fields: Vec<_> = e.0.iter().map(|p| p.field.as_str()).collect();
        for f in [
            "numerics.dp",
            "tank.depth",
            "screens[0].x",
            "probes.x[3]",
            "initial.settle",
        ] {
            assert!(fields.contains(&f), "missing {f} in {e}");
        }
    }

    #[test]
    fn too_coarse_and_too_large_dt() {
        let mut s = Scene::default();
        s.numerics.dp = 0.05;
        s.numerics.dt = 0.01;
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("too coarse"), "{e}");
        assert!(e.contains("numerics.dt"), "{e}");
    }

    /// A preset's dt is its largest step: in the deep tank of Faltinsen et al. (2000)
    /// (h = 0.6 m) the stable step at dp 7 mm is 0.1 * 9.8 mm / sqrt(9.81 * 0.6) m/s = 0.403 ms,
    /// so `standard` steps 0.40 ms and `accurate` (CFL 0.25) 1.0 ms; in T3 neither is capped.
    #[test]
    fn a_preset_dt_is_capped_at_the_stable_step_of_a_deep_tank() {
        let mut s = Scene::t3_with_screens();
        for name in ["draft", "standard", "fine", "accurate"] {
            s.numerics.preset = Some(name.into());
            let (r, note) = s.resolved_noting().unwrap();
            assert_eq!(r.numerics.dt, preset(name).unwrap().dt, "{name}");
            assert!(note.is_none(), "{name}: {note:?}");
        }
        s.tank.length = 1.73;
        s.tank.depth = 0.6;
        s.tank.height = 1.02;
        for (name, dt) in [
            ("standard", 4.0e-4),
            ("accurate", 1.0e-3),
            ("draft", 5.7e-4),
        ] {
            s.numerics.preset = Some(name.into());
            let (r, note) = s.resolved_noting().unwrap();
            assert_eq!(r.numerics.dt, dt, "{name}");
            let limit = r.stable_dt().unwrap();
            assert!(dt <= limit && dt > 0.97 * limit, "{name}: {dt} vs {limit}");
            assert!(note.unwrap().contains(name));
            r.validate().unwrap();
        }
    }

    #[test]
    fn a_tiny_dt_settles_at_the_stable_step_unless_the_settle_is_given() {
        let mut s = Scene::t3_with_screens();
        assert_eq!(s.settle_dt(), s.numerics.dt, "the default dt settles at dt");
        // 8 s at 5e-6 s is 1.6e6 steps of 2 346 particles = 3.8e9 particle steps: beyond the bound
        s.numerics.dt = 5.0e-6;
        let stable = s.stable_dt().unwrap();
        let dt = s.settle_dt();
        assert!(dt <= stable && dt > 0.9 * stable, "{dt} vs {stable}");
        s.validate().unwrap();
        // a settle the scene asks for steps at its dt, and its cost is still bounded
        s.initial.settle = Some(3.0);
        assert_eq!(s.settle_dt(), 5.0e-6);
        let e = s.validate().unwrap_err().to_string();
        assert!(
            e.contains("initial.settle") && e.contains("particle steps"),
            "{e}"
        );
        // within the bound a small dt settles at dt (2e5 steps: 4.7e8 particle steps)
        s.initial.settle = None;
        s.numerics.dt = 4.0e-5;
        assert_eq!(s.settle_dt(), 4.0e-5);
    }

    #[test]
    fn accurate_preset_selects_the_converged_scheme() {
        let mut s = Scene::t3_with_screens();
        s.numerics.preset = Some("accurate".into());
        let r = s.resolved().unwrap();
        assert_eq!(r.numerics.pressure, PressureScheme::Converged);
        assert_eq!((r.numerics.dp, r.numerics.dt), (0.007, 2.0e-3));
        assert_eq!(r.numerics.cfl, ACCURATE_CFL);
        assert_eq!(r.numerics.density, DensityOption::Summation);
        r.validate().unwrap();
        s.numerics.preset = Some("precise".into());
        let e = s.resolved().unwrap_err().to_string();
        assert!(e.contains("draft, standard, fine, accurate"), "{e}");
    }

    #[test]
    fn settle_default_is_the_equilibrium_start_except_for_a_column() {
        let mut i = Initial::default();
        assert_eq!(i.settle_time(PressureScheme::Explicit), DEFAULT_SETTLE);
        assert_eq!(
            i.settle_time(PressureScheme::Converged),
            DEFAULT_SETTLE_CONVERGED
        );
        i.column_length = Some(0.1);
        assert_eq!(i.settle_time(PressureScheme::Converged), 0.0);
        i.settle = Some(2.0);
        assert_eq!(i.settle_time(PressureScheme::Explicit), 2.0);
    }

    #[test]
    fn toml_errors_quote_at_most_one_line_of_80_characters() {
        let long = "x".repeat(500);
        let e = Scene::from_toml(&format!("{long}\nsecond line\n")).unwrap_err();
        assert!(e.starts_with("line 1, column"), "{e}");
        assert!(!e.contains(&"x".repeat(81)) && !e.contains("second"), "{e}");
        let e = Scene::from_toml("[tank]\nlength = 1.0\nlenght = 2.0\n[walls]\n").unwrap_err();
        assert!(
            e.starts_with("line 3, column 1: unknown field `lenght`"),
            "{e}"
        );
        assert!(e.contains("(the line reads: \"lenght = 2.0\")"), "{e}");
        assert!(!e.contains("[walls]") && !e.contains("length = 1.0"), "{e}");
        let e = Scene::from_toml("[tank]\nlength = \"é\"\n").unwrap_err();
        assert!(e.contains("line 2"), "{e}");
        assert!(Scene::from_toml(&" ".repeat(bounds::SCENE_BYTES + 1))
            .unwrap_err()
            .contains("1 MiB"));
    }

    #[test]
    fn scene_files_must_be_small_regular_files() {
        let e = Scene::from_file(std::path::Path::new("/dev/zero")).unwrap_err();
        assert!(e.contains("not a regular file"), "{e}");
        let e = Scene::from_file(std::path::Path::new("/")).unwrap_err();
        assert!(e.contains("not a regular file"), "{e}");
        let dir = std::env::temp_dir().join(format!("tld-scene-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let big = dir.join("big.toml");
        std::fs::write(&big, "#".repeat(bounds::SCENE_BYTES + 1)).unwrap();
        assert!(Scene::from_file(&big).unwrap_err().contains("1 MiB"));
        let binary = dir.join("binary.toml");
        std::fs::write(&binary, [b'a', 0xff, 0xfe, b'\n']).unwrap();
        let e = Scene::from_file(&binary).unwrap_err();
        assert!(e.contains("not UTF-8") && !e.contains('\u{fffd}'), "{e}");
        let ok = dir.join("ok.toml");
        std::fs::write(&ok, "[tank]\nlength = 1.2\n").unwrap();
        assert_eq!(Scene::from_file(&ok).unwrap().tank.length, 1.2);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn roundtrip_toml() {
        let s = Scene::t3_with_screens();
        let back = Scene::from_toml(&s.to_toml()).unwrap();
        assert_eq!(s, back);
    }
}
