//! The explicit ISPH time step (D5–D11, D13, D15) and its outputs (D14, containment).
//!
//! Order of one step of size dt with base acceleration a = (ax, az):
//! 1. screens (D12, only when the scene has screens): ghost velocities and drag, reaction on the fluid;
//! 2. prediction (D5): `u* = u + dt (nu lap u + g - a + f_screen/m)`, `x* = x + dt u*`;
//!    the viscous sum reuses the previous step's neighbour list (built at x*_{n-1}, which differs
//!    from x^n by O(dt^2 |du/dt|)); free-slip walls take no viscous pairs (Adami 2012);
//! 3. neighbour lists at x* (cell lists, W and grad W computed once);
//! 4. walls (D11): free-slip dummy velocity from u* (support q <= q_b, D15) and Adami pressure from P^n;
//! 5. one fused fluid pass: free-surface density (D9), divergence of u* (D6), intermediate density
//!    (D6, summation or continuity), blended PPE source (D7) and one explicit Jacobi update (D8);
//! 6. wall pressure from P^{n+1} (D11);
//! 7. correction (D10) with the symmetric pressure gradient (D3); wall pair forces (D13);
//! 8. positions `x^{n+1} = x^n + dt (u^n + u^{n+1})/2`, reflection (D15), momentum force (D13), guard.

use crate::blocks::{self, ThreadPolicy};
use crate::clock::StepClock;
use crate::gauge::StillLevel;
use crate::kernel::Wendland;
use crate::lattice::Lattice;
use crate::memory::{self, OutOfMemory};
use crate::neighbours::{at, BuildError, Neighbours};
use crate::ppe::{self, Converged, PpeStats};
use crate::scene::{
    DensityOption, Domain, ForceMethod, PressureScheme, Scene, SceneErrors, SceneProblem,
};
use rayon::prelude::*;
use std::fmt;

/// Absolute acceleration of the tank (m/s2): ax along L, az up (gravity excluded).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BaseAccel {
    /// Horizontal acceleration (m/s2).
    pub ax: f64,
    /// Vertical acceleration (m/s2), up positive.
    pub az: f64,
}

/// Force of the liquid on the tank (N), already multiplied by the breadth b.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    /// Horizontal component (N).
    pub fx: f64,
    /// Vertical component (N), up positive: -rho g h L b at rest.
    pub fz: f64,
}

/// Why a step failed: bad input, numerical blow-up or a time-step limit violation (DESIGN §3).
#[derive(Clone, Debug, PartialEq)]
pub struct StepError {
    /// Simulated time at the start of the failed step (s).
    pub time: f64,
    /// What happened, where and why.
    pub message: String,
    /// True when the step broke the limit dt <= cfl h / u_max (a smaller step may succeed).
    pub time_step_limit: bool,
}

/// Solver memory per fluid particle (bytes), measured (test `memory_per_particle` of
/// `solver/tests/resources.rs`), for the resource bounds' messages.
pub const BYTES_PER_FLUID: usize = 2400;

/// Solver memory per wall particle (bytes), measured like [`BYTES_PER_FLUID`].
pub const BYTES_PER_WALL: usize = 400;

/// How many times [`Solver::advance`] may halve its internal step when the time-step limit trips.
pub const MAX_REFINEMENTS: u32 = 3;

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "at t = {:.6} s: {}", self.time, self.message)
    }
}

impl std::error::Error for StepError {}

/// The summation-density term of the PPE (D6 option `summation`) acts only on particles whose
/// kernel-summation density is at least this fraction of the full-lattice value: near the free
/// surface the kernel is truncated and the density deficit is geometric, not a volume error.
/// Measured (T3, at rest): applying it there drives a pseudo-acoustic breathing mode (Fz ±30 %).
pub const INTERIOR_DENSITY: f64 = 0.97;

/// Bound on the relative density error fed to the PPE blend (D7); keeps the density-invariant
/// term a slow drift correction (measured: at rest T3 settles after a one-off surface
/// relaxation of ~0.5 dp, where the continuity option keeps rising ~2 mm/s).
pub const DRIFT_CAP: f64 = 0.005;

/// Fixed parameters of a built solver.
#[derive(Clone, Debug)]
pub(crate) struct Config {
    pub rho0: f64,
    pub nu: f64,
    pub g: f64,
    pub dt_max: f64,
    pub m: f64,
    pub h: f64,
    pub kernel: Wendland,
    pub eta2: f64,
    pub alpha: f64,
    pub rho_fs: f64,
    pub density: DensityOption,
    pub lattice_sum: f64,
    pub cfl: f64,
    pub length: f64,
    pub height: f64,
    pub depth: f64,
    pub breadth: f64,
    pub ceiling: bool,
    pub reflection: bool,
    pub buffer_zone: bool,
    pub q_wall: f64,
    pub force_method: ForceMethod,
    pub drift_cap: f64,
    pub interior_rho: f64,
    /// The converged pressure scheme (`crate::ppe`) replaces D8–D10.
    pub converged: bool,
    /// Distance beyond the tank walls (m) past which a fluid particle is lost (D15): the wall
    /// layers plus one kernel support, so it no longer interacts with anything.
    pub lost_margin: f64,
    /// Where fluid particles may be (`Scene::domain`): a particle outside ends the step.
    pub domain: Domain,
}

impl Config {
    /// The blended PPE source of D7 for a particle with kernel-summation density `rho_num` and
    /// velocity divergence `div` (D6; the density term only in the interior, bounded by the
    /// drift cap); `inv_dt` = 1/dt, `inv_dt2` = 1/dt^2.
    #[inline(always)]
    pub(crate) fn ppe_source(
        &self,
        rho_num: f64,
        div: f64,
        dt: f64,
        inv_dt: f64,
        inv_dt2: f64,
    ) -> f64 {
        let c = self;
        let rho_star = match c.density {
            DensityOption::Summation => rho_num / c.lattice_sum,
            DensityOption::Continuity => c.rho0 * (1.0 - dt * div),
        };
        let interior = rho_num >= c.interior_rho;
        let drho = if interior {
            ((c.rho0 - rho_star) / c.rho0).clamp(-c.drift_cap, c.drift_cap)
        } else {
            0.0
        };
        c.alpha * drho * inv_dt2 + (1.0 - c.alpha) * div * inv_dt
    }
}

/// Screen stage (D12): ghost particles at fixed x over the tank height.
#[derive(Clone, Debug)]
pub(crate) struct Screens {
    pub kernel: Wendland,
    pub shepard: bool,
    /// Screen positions (m), loss, added-mass coefficients and areas.
    pub x: Vec<f64>,
    pub cl: Vec<f64>,
    pub cm: Vec<f64>,
    pub area: Vec<f64>,
    /// Ghost spacing (m) and count per screen.
    pub dzg: f64,
    pub ng: usize,
    /// Ghost velocities of the previous step (state, for a_s = dU/dt).
    pub u_prev: Vec<f64>,
    pub have_prev: bool,
    /// Per-screen force on the tank (N/m) of the last step.
    pub force: Vec<f64>,
    /// Per-screen scratch (the screens are processed in parallel).
    work: Vec<ScreenWork>,
}

impl Screens {
    /// The screen stage of a scene with screens, its scratch sized for the particles near each
    /// screen at rest with room for twice as many (it grows, fallibly, beyond).
    fn new(scene: &Scene, lat: &Lattice, h: f64) -> Result<Screens, OutOfMemory> {
        let what = "the screens";
        let hs = scene.screen_options.h_factor * h;
        let kernel = Wendland::new(hs);
        let reach = kernel.support();
        let ng = ((scene.tank.height / lat.dz) - 1e-9).ceil() as usize;
        let ns = scene.screens.len();
        let rows = (scene.tank.depth / lat.dz).round();
        let band = (2.0 * (2.0 * reach / lat.dx + 2.0) * rows).min(lat.fluid.len() as f64) as usize;
        let per_particle = (2.0 * reach / lat.dz) as usize + 2;
        let mut work = Vec::with_capacity(ns);
        for _ in 0..ns {
            work.push(ScreenWork {
                u: memory::filled(ng, 0.0, what)?,
                sw: memory::filled(ng, 0.0, what)?,
                svw: memory::filled(ng, 0.0, what)?,
                fg: memory::filled(ng, 0.0, what)?,
                band: memory::with_capacity(band, what)?,
                range: memory::with_capacity(band, what)?,
                fi: memory::with_capacity(band, what)?,
                wcache: memory::with_capacity(band * per_particle, what)?,
            });
        }
        Ok(Screens {
            kernel,
            shepard: scene.screen_options.shepard,
            x: scene
                .screens
                .iter()
                .map(|s| s.x * scene.tank.length)
                .collect(),
            cl: scene.screens.iter().map(|s| s.cl).collect(),
            cm: scene.screens.iter().map(|s| s.cm).collect(),
            area: scene.screens.iter().map(|s| s.area).collect(),
            dzg: lat.dz,
            ng,
            u_prev: memory::filled(ns * ng, 0.0, what)?,
            have_prev: false,
            force: memory::filled(ns, 0.0, what)?,
            work,
        })
    }
}

/// Scratch of one screen's stage (no allocation once sized).
#[derive(Clone, Debug)]
struct ScreenWork {
    /// Per-ghost scratch: velocity, kernel sums, and the reaction per unit kernel weight
    /// -F_g / sum_f W_gf (F_g the ghost's force per unit breadth, N/m).
    u: Vec<f64>,
    sw: Vec<f64>,
    svw: Vec<f64>,
    fg: Vec<f64>,
    /// Fluid particles within the band of the screen.
    band: Vec<u32>,
    /// Ghosts lo..hi within the screen kernel's reach of each band particle.
    range: Vec<(u32, u32)>,
    /// Reaction acceleration times m of each band particle (applied in screen order).
    fi: Vec<f64>,
    /// Kernel weights of (band particle, ghost) pairs.
    wcache: Vec<f64>,
}

/// The explicit ISPH TLD solver: particles, neighbour lists and the effects of its scene.
pub struct Solver {
    pub(crate) cfg: Config,
    pub(crate) screens: Option<Screens>,
    probes: Vec<f64>,
    /// The equilibrium arrangement at rest that zeroes the probes (D14).
    still: StillLevel,
    // fluid state
    pub(crate) x: Vec<f64>,
    pub(crate) z: Vec<f64>,
    pub(crate) u: Vec<f64>,
    pub(crate) w: Vec<f64>,
    pub(crate) p: Vec<f64>,
    /// Intermediate positions of the last step: the neighbour lists were built there.
    pub(crate) xs: Vec<f64>,
    pub(crate) zs: Vec<f64>,
    pub(crate) time: f64,
    pub(crate) steps: u64,
    pub(crate) force_momentum: Force,
    pub(crate) force_walls: Force,
    pub(crate) reflections: u64,
    pub(crate) refinements: u64,
    /// Position on the step grid of `advance` and its pending partial step (state).
    pub(crate) clock: StepClock,
    /// Reused snapshot of the state at the start of `advance` (step refinement).
    snapshot: Option<crate::state::SolverState>,
    /// How many of the pool's threads the steps use (timing only, never a number).
    threads: blocks::StepThreads,
    // scratch
    /// [x*, z*, u*, w*] of the step's fluid particles, packed so that a pass reads a neighbour's
    /// intermediate state in one load (written by the prediction, D5).
    star: Vec<[f64; 4]>,
    us: Vec<f64>,
    ws: Vec<f64>,
    p_new: Vec<f64>,
    rho_num: Vec<f64>,
    ax_extra: Vec<f64>,
    fwx: Vec<f64>,
    fwz: Vec<f64>,
    // walls
    wx: Vec<f64>,
    wz: Vec<f64>,
    wnx: Vec<f64>,
    wnz: Vec<f64>,
    wp: Vec<f64>,
    wu: Vec<f64>,
    ww: Vec<f64>,
    wsum: Vec<f64>,
    wbody: Vec<f64>,
    nl: Neighbours,
    /// The converged pressure stage (scene `numerics.pressure = "converged"`), else the
    /// explicit D8–D10 passes.
    converged: Option<Box<Converged>>,
}

impl Solver {
    /// Build a solver at rest (flat surface, hydrostatic pressure) from a validated scene.
    ///
    /// Every resource is bounded by [`Scene::validate`] first (`scene::bounds`); the arrays are
    /// then allocated fallibly, so a scene too large for the process's memory is an error
    /// (field `numerics.dp`), not an abort.
    pub fn new(scene: &Scene) -> Result<Solver, SceneErrors> {
        let scene = scene.resolved()?;
        scene.validate()?;
        let dims = crate::lattice::Dims::of(&scene);
        let out_of_memory = |e: OutOfMemory| {
            SceneErrors(vec![SceneProblem {
                field: "numerics.dp".into(),
                reason: format!(
                    "{e}: {} fluid and {} wall particles (about {:.0} MB) do not fit in this \
                     process's memory; use a coarser dp or a smaller tank",
                    dims.n_fluid(),
                    dims.n_wall(),
                    (dims.n_fluid() * BYTES_PER_FLUID as f64
                        + dims.n_wall() * BYTES_PER_WALL as f64)
                        / 1e6
                ),
            }])
        };
        let built = |e: BuildError| match e {
            BuildError::Memory(e) => out_of_memory(e),
            e => SceneErrors(vec![SceneProblem {
                field: "numerics.dp".into(),
                reason: format!("the start lattice: {e}"),
            }]),
        };
        let mut s = Solver::allocate(&scene).map_err(built)?;
        s.set_forces_at_rest();
        let xc = memory::copy(&s.x, "the fluid particles").map_err(out_of_memory)?;
        let zc = memory::copy(&s.z, "the fluid particles").map_err(out_of_memory)?;
        s.rebuild_neighbours(&xc, &zc).map_err(built)?;
        let settle = scene.initial.settle_time(scene.numerics.pressure);
        if settle > 0.0 {
            let st = crate::start::settled(&scene, settle).map_err(|e| {
                SceneErrors(vec![SceneProblem {
                    field: "initial.settle".into(),
                    reason: format!("the settling run failed: {e}"),
                }])
            })?;
            s.start_from(&st).map_err(built)?;
        }
        let c = &s.cfg;
        s.still = StillLevel::new(&s.x, &s.z, &s.probes, &c.kernel, c.m, c.rho0);
        Ok(s)
    }

    /// The solver of a validated scene at rest, every array allocated fallibly (the neighbour
    /// lists not built yet).
    fn allocate(scene: &Scene) -> Result<Solver, BuildError> {
        let lat = Lattice::new(scene)?;
        let n = &scene.numerics;
        let h = n.h_dp * n.dp;
        let kernel = Wendland::new(h);
        let rho0 = scene.liquid.rho;
        let domain = scene.domain();
        let cfg = Config {
            rho0,
            nu: scene.liquid.nu,
            g: scene.liquid.g,
            dt_max: n.dt,
            m: rho0 * lat.dx * lat.dz,
            h,
            kernel,
            eta2: (n.eta_h * h).powi(2),
            alpha: n.alpha,
            rho_fs: n.free_surface * rho0,
            density: n.density,
            lattice_sum: kernel.lattice_sum(n.dp),
            cfl: n.cfl,
            length: scene.tank.length,
            height: scene.tank.height,
            depth: scene.tank.depth,
            breadth: scene.tank.breadth,
            ceiling: scene.tank.ceiling,
            reflection: scene.containment.reflection,
            buffer_zone: scene.containment.buffer_zone,
            q_wall: scene.containment.wall_velocity_q,
            force_method: n.force,
            interior_rho: INTERIOR_DENSITY * kernel.lattice_sum(n.dp) * rho0,
            drift_cap: DRIFT_CAP,
            lost_margin: scene.walls.layers as f64 * n.dp + kernel.support(),
            converged: n.pressure == PressureScheme::Converged,
            domain,
        };
        let nf = lat.fluid.len();
        let nw = lat.wall.len();
        let fluid = "the fluid particles";
        let walls = "the wall particles";
        let x = memory::collect(lat.fluid.iter().map(|p| p[0]), fluid)?;
        let z = memory::collect(lat.fluid.iter().map(|p| p[1]), fluid)?;
        let p = memory::collect(z.iter().map(|&z| rho0 * cfg.g * (cfg.depth - z)), fluid)?;
        let wx = memory::collect(lat.wall.iter().map(|p| p[0]), walls)?;
        let wz = memory::collect(lat.wall.iter().map(|p| p[1]), walls)?;
        let screens = if scene.screens.is_empty() {
            None
        } else {
            Some(Screens::new(scene, &lat, h)?)
        };
        // the walls lie inside the domain by construction (`Scene::domain`)
        let nl = Neighbours::new(nf, (&wx, &wz), &kernel, &domain)?;
        let zeros = |n: usize, what| memory::filled(n, 0.0, what);
        let mut s = Solver {
            screens,
            probes: scene
                .probes
                .x
                .iter()
                .map(|f| f * scene.tank.length)
                .collect(),
            still: StillLevel::empty(),
            xs: memory::copy(&x, fluid)?,
            zs: memory::copy(&z, fluid)?,
            u: zeros(nf, fluid)?,
            w: zeros(nf, fluid)?,
            p,
            x,
            z,
            time: 0.0,
            steps: 0,
            force_momentum: Force::default(),
            force_walls: Force::default(),
            reflections: 0,
            refinements: 0,
            clock: StepClock::default(),
            snapshot: None,
            threads: blocks::StepThreads::from_env(),
            star: memory::filled(nf, [0.0; 4], fluid)?,
            us: zeros(nf, fluid)?,
            ws: zeros(nf, fluid)?,
            p_new: zeros(nf, fluid)?,
            rho_num: zeros(nf, fluid)?,
            ax_extra: zeros(nf, fluid)?,
            fwx: zeros(nf, fluid)?,
            fwz: zeros(nf, fluid)?,
            wnx: memory::collect(lat.normal.iter().map(|n| n[0]), walls)?,
            wnz: memory::collect(lat.normal.iter().map(|n| n[1]), walls)?,
            wp: zeros(nw, walls)?,
            wu: zeros(nw, walls)?,
            ww: zeros(nw, walls)?,
            wsum: zeros(nw, walls)?,
            wbody: zeros(nw, walls)?,
            converged: if cfg.converged {
                Some(Box::new(Converged::new(
                    &n.converged,
                    &kernel,
                    n.dp,
                    nf,
                    nw,
                )?))
            } else {
                None
            },
            wx,
            wz,
            nl,
            cfg,
        };
        // the snapshot of `advance`'s step refinement, allocated now rather than at the first step
        s.snapshot = Some(s.try_state()?);
        Ok(s)
    }

    /// Both D13 force estimates of the liquid at rest: Fx = 0, Fz = −(liquid weight) (DESIGN §2).
    fn set_forces_at_rest(&mut self) {
        let weight = -self.total_mass() * self.cfg.g * self.cfg.breadth;
        self.force_momentum = Force {
            fx: 0.0,
            fz: weight,
        };
        self.force_walls = self.force_momentum;
    }

    /// Candidate-list build positions (state: a restore rebuilds identical lists from them).
    pub(crate) fn nl_candidate_positions(&self) -> (&[f64], &[f64]) {
        self.nl.candidate_positions()
    }

    /// Rebuild the candidate lists at (xc, zc) and the neighbour lists at the stored intermediate
    /// positions (after a state restore).
    pub(crate) fn rebuild_neighbours(&mut self, xc: &[f64], zc: &[f64]) -> Result<(), BuildError> {
        self.nl
            .rebuild_candidates(xc, zc, &self.wx, &self.wz, &self.cfg.kernel)?;
        self.refresh_neighbours()?;
        self.nl.compact_all();
        Ok(())
    }

    /// Neighbour lists and pair quantities at the intermediate positions x* (candidate lists
    /// rebuilt only when a particle moved more than half the skin).
    fn refresh_neighbours(&mut self) -> Result<(), BuildError> {
        self.nl.build(
            &self.xs,
            &self.zs,
            &self.wx,
            &self.wz,
            &self.cfg.kernel,
            self.cfg.eta2,
        )
    }

    /// Simulated time of the state (s): the end of the last completed internal step.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Number of internal steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Internal time step bound dt (s).
    pub fn dt(&self) -> f64 {
        self.cfg.dt_max
    }

    /// Number of fluid particles.
    pub fn n_fluid(&self) -> usize {
        self.x.len()
    }

    /// Number of wall (dummy) particles, lid included.
    pub fn n_wall(&self) -> usize {
        self.wx.len()
    }

    /// Number of screen ghost particles (0 without screens).
    pub fn n_screen(&self) -> usize {
        self.screens.as_ref().map_or(0, |s| s.x.len() * s.ng)
    }

    /// Mass of one fluid particle per unit breadth (kg/m).
    pub fn particle_mass(&self) -> f64 {
        self.cfg.m
    }

    /// Smoothing length h (m).
    pub fn smoothing_length(&self) -> f64 {
        self.cfg.h
    }

    /// Total liquid mass per unit breadth (kg/m).
    pub fn total_mass(&self) -> f64 {
        self.cfg.m * self.x.len() as f64
    }

    /// Liquid mass m_w = rho L h b (kg).
    pub fn liquid_mass(&self) -> f64 {
        self.total_mass() * self.cfg.breadth
    }

    /// Fluid positions (x, z) in m.
    pub fn positions(&self) -> (&[f64], &[f64]) {
        (&self.x, &self.z)
    }

    /// Fluid velocities relative to the tank (u, w) in m/s.
    pub fn velocities(&self) -> (&[f64], &[f64]) {
        (&self.u, &self.w)
    }

    /// Fluid pressures (Pa).
    pub fn pressures(&self) -> &[f64] {
        &self.p
    }

    /// Wall particle positions (x, z) and their pressures of the last step (Pa).
    pub fn walls(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.wx, &self.wz, &self.wp)
    }

    /// Tank force (N) by the scene's D13 method.
    pub fn force(&self) -> Force {
        match self.cfg.force_method {
            ForceMethod::Momentum => self.force_momentum,
            ForceMethod::Walls => self.force_walls,
        }
    }

    /// Tank force from the change of fluid momentum (D13 cross-check form, eq. 6.24–6.25), N.
    pub fn force_momentum(&self) -> Force {
        self.force_momentum
    }

    /// Tank force from the fluid–wall pair pressure forces plus the screen reactions (D13), N.
    pub fn force_walls(&self) -> Force {
        self.force_walls
    }

    /// Horizontal force of each screen on the tank in the last step (N, times b).
    pub fn screen_forces(&self) -> Vec<f64> {
        self.screens.as_ref().map_or(Vec::new(), |s| {
            s.force.iter().map(|f| f * self.cfg.breadth).collect()
        })
    }

    /// Number of particle reflections (D15) so far.
    pub fn reflections(&self) -> u64 {
        self.reflections
    }

    /// Fraction of fluid particles inside the tank (containment health): between its walls and
    /// below their top, 0 <= x <= L and 0 <= z <= H, with or without a lid (liquid above the wall
    /// top of an open tank, spray or liquid thrown out, is not inside).
    pub fn fluid_inside(&self) -> f64 {
        let (l, top) = (self.cfg.length, self.cfg.height);
        let inside = self
            .x
            .iter()
            .zip(&self.z)
            .filter(|(&x, &z)| (0.0..=l).contains(&x) && (0.0..=top).contains(&z))
            .count();
        inside as f64 / self.x.len() as f64
    }

    /// Kinetic energy of the liquid relative to the tank (J, times b).
    pub fn kinetic_energy(&self) -> f64 {
        let s: f64 = self.u.iter().zip(&self.w).map(|(u, w)| u * u + w * w).sum();
        0.5 * self.cfg.m * s * self.cfg.breadth
    }

    /// Maximum particle speed relative to the tank (m/s).
    pub fn max_speed(&self) -> f64 {
        self.u
            .iter()
            .zip(&self.w)
            .map(|(u, w)| u * u + w * w)
            .fold(0.0, f64::max)
            .sqrt()
    }

    /// Probe positions (m).
    pub fn probe_positions(&self) -> &[f64] {
        &self.probes
    }

    /// Free-surface elevation at each probe (D14), m, measured from the still level of the
    /// scene at rest (as a gauge is zeroed at still water): 0 at rest ([`crate::gauge`]).
    pub fn probe_elevations(&self) -> Vec<f64> {
        (0..self.probes.len()).map(|k| self.probe_eta(k)).collect()
    }

    /// [`Solver::probe_elevations`] with the probes in parallel (the same values), for callers
    /// already inside the thread pool, such as the FMU's doStep.
    pub fn probe_elevations_par(&self) -> Vec<f64> {
        blocks::with_width(self.threads.last_width(), || {
            (0..self.probes.len())
                .into_par_iter()
                .with_min_len(blocks::min_len(self.probes.len()))
                .map(|k| self.probe_eta(k))
                .collect()
        })
    }

    /// Raw free-surface elevation at each probe (D14): the surface height minus the nominal
    /// depth h, without the still-level zero (at rest it reads the discrete still level, a
    /// fraction of dp below 0).
    pub fn probe_elevations_raw(&self) -> Vec<f64> {
        self.probes
            .iter()
            .map(|&xp| self.raw_elevation_at(xp))
            .collect()
    }

    fn probe_eta(&self, k: usize) -> f64 {
        self.surface_height(self.probes[k]) - self.still.at_probe(k)
    }

    fn surface_height(&self, xp: f64) -> f64 {
        let c = &self.cfg;
        crate::gauge::surface_height(&self.x, &self.z, xp, &c.kernel, c.m, c.rho0).unwrap_or(0.0)
    }

    /// Free-surface elevation at x = xp (D14) above the still level of the scene at rest (m).
    pub fn elevation_at(&self, xp: f64) -> f64 {
        let c = &self.cfg;
        self.surface_height(xp) - self.still.height_at(xp, &c.kernel, c.m, c.rho0)
    }

    /// Raw free-surface elevation at x = xp (D14): the highest z where sum_j m W(xp, z) >=
    /// 0.5 rho0, linearly interpolated, minus the nominal depth h (−h for a dry column).
    pub fn raw_elevation_at(&self, xp: f64) -> f64 {
        self.surface_height(xp) - self.cfg.depth
    }

    /// Raw elevation of the still surface at x = xp (m): the level, relative to the nominal
    /// depth h, that [`Solver::elevation_at`] is measured from.
    pub fn still_level_at(&self, xp: f64) -> f64 {
        let c = &self.cfg;
        self.still.height_at(xp, &c.kernel, c.m, c.rho0) - c.depth
    }

    /// Advance by `duration` seconds (> 0) of the caller's time with the acceleration `a` held
    /// over them, on the solver's own step grid (module `clock`): every internal step of
    /// exactly dt whose end the call reaches is taken, each driven by the time average of the
    /// held accelerations over it; a remainder shorter than dt stays pending for the next call.
    /// Returns the number of internal steps completed (0 when the call ends inside the pending
    /// step: the state and its outputs are unchanged). [`Solver::time`] is then the time of the
    /// last completed step, less than dt behind the caller's ([`Solver::reached`]).
    ///
    /// When a step breaks the time-step limit (DESIGN §3: dt <= cfl h / u_max, e.g. a splash at
    /// resonance) the call's internal steps are all redone from the call's initial state, each
    /// split in two, up to [`MAX_REFINEMENTS`] times; [`Solver::refinements`] counts these
    /// events. The limit is never exceeded silently: if the finest split still breaks it, the
    /// error is returned (the grid position and the pending step are then left as before the
    /// call, the particles as the failed step left them).
    pub fn advance(&mut self, duration: f64, a: BaseAccel) -> Result<u64, StepError> {
        let fail = |message: String| StepError {
            time: self.time,
            message,
            time_step_limit: false,
        };
        if !(duration.is_finite() && duration > 0.0) {
            return Err(fail(format!(
                "step size must be finite and > 0, got {duration}"
            )));
        }
        if !(a.ax.is_finite() && a.az.is_finite()) {
            return Err(fail(format!(
                "non-finite base acceleration ax = {}, az = {}",
                a.ax, a.az
            )));
        }
        let dt = self.cfg.dt_max;
        let plan = self.clock.plan(duration, a, dt);
        if plan.steps == 0 {
            self.clock = plan.next;
            return Ok(0);
        }
        let mut snapshot = match self.snapshot.take() {
            Some(s) => s,
            None => self.try_state().map_err(|e| StepError {
                time: self.time,
                message: e.to_string(),
                time_step_limit: false,
            })?,
        };
        self.state_into(&mut snapshot);
        let k0 = self.clock.k;
        let mut result: Result<(), StepError> = Ok(());
        for refine in 0..=MAX_REFINEMENTS {
            let split = 1u64 << refine;
            let sub = dt / split as f64;
            result = (0..plan.steps).try_for_each(|j| {
                let aj = if j == 0 { plan.first } else { a };
                for _ in 0..split {
                    self.step_on_grid(sub, aj)?;
                }
                self.time = self.clock.grid_time(k0 + j + 1, dt);
                Ok(())
            });
            match &result {
                Err(e) if e.time_step_limit && refine < MAX_REFINEMENTS => {
                    if let Err(message) = self.set_state(&snapshot) {
                        result = Err(StepError {
                            time: snapshot.time(),
                            message: format!("restoring the start of the step: {message}"),
                            time_step_limit: false,
                        });
                        break;
                    }
                    self.refinements = self.refinements.saturating_add(1);
                }
                _ => break,
            }
        }
        self.snapshot = Some(snapshot);
        result?;
        self.clock = plan.next;
        Ok(plan.steps)
    }

    /// Internal steps a call of [`Solver::advance`] covering `duration` seconds would take
    /// (before any refinement at the time-step limit): the cost of that call.
    pub fn steps_for(&self, duration: f64) -> u64 {
        self.clock.steps_for(duration, self.cfg.dt_max)
    }

    /// The caller's time reached by [`Solver::advance`] (s): [`Solver::time`] plus the covered
    /// part of the pending internal step.
    pub fn reached(&self) -> f64 {
        self.time + self.clock.into
    }

    /// Number of times [`Solver::advance`] halved its internal step to respect the time-step limit.
    pub fn refinements(&self) -> u64 {
        self.refinements
    }

    /// One raw internal step of size dt (at most the scene's dt) with base acceleration a,
    /// outside the step grid of [`Solver::advance`]: a later `advance` starts a new grid at
    /// the time this step reaches (a pending partial step of an earlier `advance` is dropped).
    pub fn step(&mut self, dt: f64, a: BaseAccel) -> Result<(), StepError> {
        self.step_on_grid(dt, a)?;
        self.clock = StepClock::at(self.time);
        Ok(())
    }

    /// Which of the pool's threads the steps use ([`ThreadPolicy`]; default `TLD_STEP_THREADS`,
    /// else [`ThreadPolicy::Auto`]). Never changes a number, only the wall time.
    pub fn set_thread_policy(&mut self, policy: ThreadPolicy) {
        self.threads.set_policy(policy);
    }

    /// The thread policy of the steps.
    pub fn thread_policy(&self) -> ThreadPolicy {
        self.threads.policy()
    }

    /// Threads the last step used (0 before the first step).
    pub fn step_threads(&self) -> usize {
        self.threads.last_width()
    }

    /// A message for the host's log about the thread choice (a new choice under
    /// [`ThreadPolicy::Auto`], or a bad `TLD_STEP_THREADS`), once.
    pub fn take_thread_note(&mut self) -> Option<String> {
        self.threads.take_note()
    }

    /// One internal step: the body of [`Solver::step`] and of the grid steps of `advance`, at
    /// the width the thread choice gives (`blocks`).
    fn step_on_grid(&mut self, dt: f64, a: BaseAccel) -> Result<(), StepError> {
        let mut threads = std::mem::replace(
            &mut self.threads,
            blocks::StepThreads::new(ThreadPolicy::All),
        );
        let r = threads.step(|| self.step_at_width(dt, a));
        self.threads = threads;
        r
    }

    /// [`Solver::step_on_grid`] inside the width of its thread choice.
    fn step_at_width(&mut self, dt: f64, a: BaseAccel) -> Result<(), StepError> {
        let t = self.time;
        let fail = |message: String| StepError {
            time: t,
            message,
            time_step_limit: false,
        };
        let fail = &fail;
        if !(a.ax.is_finite() && a.az.is_finite()) {
            return Err(fail(format!(
                "non-finite base acceleration ax = {}, az = {}",
                a.ax, a.az
            )));
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(fail(format!("time step must be finite and > 0, got {dt}")));
        }
        let (bx, bz) = (-a.ax, -self.cfg.g - a.az); // body force per unit mass in the tank frame (D5)
        self.screen_stage(dt).map_err(fail)?;
        self.predict(dt, bx, bz);
        self.refresh_neighbours().map_err(|e| fail(e.to_string()))?;
        self.walls_from_fluid(dt, bx, bz);
        if self.converged.is_some() {
            self.converged_pressure(dt, bx, bz).map_err(fail)?;
        } else {
            self.pressure_update(dt);
            self.wall_pressure();
            self.correct(dt);
        }
        self.finish(dt, a).map_err(|(limit, message)| StepError {
            time: t,
            message,
            time_step_limit: limit,
        })?;
        if let Some(cv) = &self.converged {
            cv.shift(
                &self.nl,
                ppe::Shift {
                    cfg: &self.cfg,
                    dt,
                    star: &self.star,
                    wx: &self.wx,
                    wz: &self.wz,
                    x: &mut self.x,
                    z: &mut self.z,
                    u: &self.u,
                    w: &self.w,
                },
            );
        }
        self.time += dt;
        // saturating: a restored state may carry any count
        self.steps = self.steps.saturating_add(1);
        Ok(())
    }

    /// D12: screen ghost velocities, Morison forces, reaction distributed to the fluid. The
    /// screens are independent until their reactions are added to the fluid (in screen order).
    ///
    /// The scratch grows (fallibly) when more particles crowd near a screen than it holds.
    fn screen_stage(&mut self, dt: f64) -> Result<(), String> {
        let Some(s) = self.screens.as_mut() else {
            return Ok(());
        };
        let m = self.cfg.m;
        let vol = m / self.cfg.rho0;
        let rho0 = self.cfg.rho0;
        let lattice_sum = self.cfg.lattice_sum;
        let (x, z, u) = (&self.x, &self.z, &self.u);
        let (kernel, shepard, have_prev, dzg, ng) = (s.kernel, s.shepard, s.have_prev, s.dzg, s.ng);
        let reach = kernel.support();
        let (sx, cl, cm, area) = (&s.x, &s.cl, &s.cm, &s.area);
        // the reactions of the last step sit on its band particles only: clear just those (a
        // full-array clear from this thread would pull the other thread's block into its cache)
        for w in &s.work {
            for &i in &w.band {
                self.ax_extra[i as usize] = 0.0;
            }
        }
        let ns = s.work.len();
        s.work
            .par_iter_mut()
            .zip(s.u_prev.par_chunks_mut(ng))
            .zip(s.force.par_iter_mut())
            .enumerate()
            .with_min_len(blocks::min_len(ns))
            .try_for_each(|(k, ((sw, u_prev), force))| -> Result<(), OutOfMemory> {
                let xs = sx[k];
                let what = "the screens";
                sw.band.clear();
                for (i, &x) in x.iter().enumerate() {
                    if (x - xs).abs() < reach {
                        memory::grow(&mut sw.band, 1, what)?;
                        sw.band.push(i as u32);
                    }
                }
                sw.u.iter_mut().for_each(|v| *v = 0.0);
                sw.sw.iter_mut().for_each(|v| *v = 0.0);
                sw.svw.iter_mut().for_each(|v| *v = 0.0);
                let ghost_range = |z: f64| {
                    // ghosts lo..hi (empty for a particle beyond the screen's top or bottom)
                    let lo = ((((z - reach) / dzg) - 0.5).ceil().max(0.0) as usize).min(ng);
                    let hi = ((((z + reach) / dzg) - 0.5).floor() as i64).min(ng as i64 - 1);
                    (lo, (hi + 1).max(lo as i64) as usize)
                };
                // one kernel evaluation per (particle, ghost) pair, cached for the distribution below
                sw.wcache.clear();
                sw.range.clear();
                memory::grow(&mut sw.range, sw.band.len(), what)?;
                for &i in &sw.band {
                    let i = i as usize;
                    let (lo, hi) = ghost_range(z[i]);
                    sw.range.push((lo as u32, hi as u32));
                    let c0 = sw.wcache.len();
                    memory::grow(&mut sw.wcache, hi - lo, what)?;
                    sw.wcache.resize(c0 + (hi - lo), 0.0);
                    let wgt = &mut sw.wcache[c0..];
                    ghost_weights(&kernel, x[i] - xs, z[i], dzg, lo, wgt);
                    let (su, ssvw, ssw) =
                        (&mut sw.u[lo..hi], &mut sw.svw[lo..hi], &mut sw.sw[lo..hi]);
                    for (((su, ssvw), ssw), &wgt) in su.iter_mut().zip(ssvw).zip(ssw).zip(&*wgt) {
                        *su += vol * u[i] * wgt;
                        *ssvw += vol * wgt;
                        *ssw += wgt;
                    }
                }
                // screen velocity U_s (un-normalised by default, D12), drag + added mass per ghost
                let mut total = 0.0;
                for (g, up) in u_prev.iter_mut().enumerate() {
                    let ug = if shepard {
                        if sw.svw[g] > 0.5 * lattice_sum {
                            sw.u[g] / sw.svw[g]
                        } else {
                            0.0
                        }
                    } else {
                        sw.u[g]
                    };
                    let acc = if have_prev { (ug - *up) / dt } else { 0.0 };
                    *up = ug;
                    let f = screen_force(cl[k], cm[k], area[k], rho0, ug, acc) * dzg;
                    total += f;
                    // the ghost's reaction per unit kernel weight: -F_s / sum_f' W_sf'
                    sw.fg[g] = if sw.sw[g] > 0.0 { -f / sw.sw[g] } else { 0.0 };
                }
                *force = total;
                // reaction -F_s W_sf / sum_f' W_sf' from every ghost onto the fluid
                let mut c0 = 0;
                sw.fi.clear();
                memory::grow(&mut sw.fi, sw.range.len(), what)?;
                for &(lo, hi) in &sw.range {
                    let (lo, hi) = (lo as usize, hi as usize);
                    let wgt = &sw.wcache[c0..c0 + (hi - lo)];
                    c0 += hi - lo;
                    let fi: f64 = sw.fg[lo..hi].iter().zip(wgt).map(|(fr, w)| fr * w).sum();
                    sw.fi.push(fi);
                }
                Ok(())
            })?;
        s.have_prev = true;
        for w in &s.work {
            for (&i, &fi) in w.band.iter().zip(&w.fi) {
                self.ax_extra[i as usize] += fi / m;
            }
        }
        Ok(())
    }

    /// D5: predicted velocity and position.
    fn predict(&mut self, dt: f64, bx: f64, bz: f64) {
        let c = &self.cfg;
        let (x, z, u, w) = (&self.x, &self.z, &self.u, &self.w);
        let ff = &self.nl.ff;
        let screens = self.screens.is_some();
        let ax_extra = &self.ax_extra;
        let visc = c.nu > 0.0;
        // nu lap u (D4, Morris): 4 m nu / (2 rho0) * x.gradW / (r^2 + eta^2) = -(2 m nu / rho0) c_ij,
        // with the pair factor c_ij of the list built at x*_{n-1} (differs from x^n by O(dt^2)).
        let kv = 2.0 * c.m * c.nu / c.rho0;
        self.us
            .par_iter_mut()
            .zip(self.ws.par_iter_mut())
            .zip(self.xs.par_iter_mut().zip(self.zs.par_iter_mut()))
            .zip(self.star.par_iter_mut())
            .enumerate()
            .with_min_len(blocks::min_len(self.x.len()))
            .for_each(|(i, (((us, ws), (xs, zs)), star))| {
                let (mut lu, mut lw) = (0.0, 0.0);
                if visc {
                    for nb in ff.of(i) {
                        let j = nb.j as usize;
                        // SAFETY: list indices are within the fluid arrays (`at`).
                        let (uj, wj) = unsafe { (at(u, j), at(w, j)) };
                        lu -= nb.c() * (u[i] - uj);
                        lw -= nb.c() * (w[i] - wj);
                    }
                    lu *= kv;
                    lw *= kv;
                }
                let extra = if screens { ax_extra[i] } else { 0.0 };
                *us = u[i] + dt * (lu + bx + extra);
                *ws = w[i] + dt * (lw + bz);
                *xs = x[i] + dt * *us;
                *zs = z[i] + dt * *ws;
                *star = [*xs, *zs, *us, *ws];
            });
    }

    /// D11: free-slip dummy velocities from u* (support q <= q_b) and Adami pressure from P^n.
    /// Stores the kernel sum and body-force term per wall for the second pressure pass.
    ///
    /// The normal component is reflected about the uniform body-force increment dt (g - a):
    /// `u_w = u~ - 2 ((u~ - dt b) . n) n`. A uniform field is divergence-free and its wall
    /// condition is already carried by the body-force term of the Adami pressure (Neumann
    /// condition); reflecting it as well made the discrete hydrostatic state inconsistent (a
    /// spurious compression source at every wall each step: measured, the bottom pressure crept
    /// up 10 % and the column rose ~1 dp in 4 s at rest).
    fn walls_from_fluid(&mut self, dt: f64, bx: f64, bz: f64) {
        let c = &self.cfg;
        let (star, p) = (&self.star, &self.p);
        let (wx, wz, wnx, wnz) = (&self.wx, &self.wz, &self.wnx, &self.wnz);
        let [_, _, wf] = self.nl.fused();
        let rq2 = (c.q_wall * c.h).powi(2);
        self.wp
            .par_iter_mut()
            .zip(self.wu.par_iter_mut().zip(self.ww.par_iter_mut()))
            .zip(self.wsum.par_iter_mut().zip(self.wbody.par_iter_mut()))
            .enumerate()
            .with_min_len(blocks::min_len(self.wx.len()))
            .for_each(|(k, ((wp, (wu, ww)), (wsum, wbody)))| {
                let (mut sw, mut spw, mut sxw, mut szw) = (0.0, 0.0, 0.0, 0.0);
                let (mut svw, mut su, mut sv) = (0.0, 0.0, 0.0);
                let visit = |j: usize, w: f64, _: f64, _: f64| {
                    // SAFETY: list indices are within the fluid arrays (`at`).
                    let ([xj, zj, uj, wj], pj) = unsafe { (at(star, j), at(p, j)) };
                    let dx = wx[k] - xj;
                    let dz = wz[k] - zj;
                    sw += w;
                    spw += pj * w;
                    sxw += dx * w;
                    szw += dz * w;
                    if dx * dx + dz * dz <= rq2 {
                        svw += w;
                        su += uj * w;
                        sv += wj * w;
                    }
                };
                // SAFETY: each wall is visited once, by the thread of its block.
                unsafe { wf.visit(k, visit) };
                *wsum = sw;
                if sw > 0.0 {
                    *wbody = c.rho0 * (bx * sxw + bz * szw);
                    *wp = ((spw + *wbody) / sw).max(0.0);
                } else {
                    *wbody = 0.0;
                    *wp = 0.0;
                }
                if svw > 0.0 {
                    let (ux, uz) = (su / svw, sv / svw);
                    let un = (ux - dt * bx) * wnx[k] + (uz - dt * bz) * wnz[k];
                    *wu = ux - 2.0 * un * wnx[k];
                    *ww = uz - 2.0 * un * wnz[k];
                } else {
                    // no fluid within the velocity support: u = 0 (D11). Measured alternatives
                    // (the body-force increment, or the full-support average) made the column
                    // compress slowly at rest (bottom pressure -3.8 % over 60 s); u = 0 holds it.
                    // The converged scheme resolves the divergence this leaves at the wall
                    // every step: it takes the uniform body-force increment, divergence-free.
                    (*wu, *ww) = if c.converged {
                        (dt * bx, dt * bz)
                    } else {
                        (0.0, 0.0)
                    };
                }
            });
    }

    /// D6–D9: one fused pass over the fluid at x*: free-surface density, divergence of u*,
    /// intermediate density, blended source and one explicit Jacobi update of the PPE.
    fn pressure_update(&mut self, dt: f64) {
        let c = &self.cfg;
        let (star, p) = (&self.star, &self.p);
        let (wx, wz, wu, ww, wp) = (&self.wx, &self.wz, &self.wu, &self.ww, &self.wp);
        let [ff, fw, _] = self.nl.fused();
        let w0 = c.kernel.w(0.0);
        let kc = 2.0 * c.m / (c.rho0 * c.rho0); // 8 m / (rho_i + rho_j)^2 with rho = rho0
        let inv_dt = 1.0 / dt;
        let inv_dt2 = inv_dt * inv_dt;
        self.p_new
            .par_iter_mut()
            .zip(self.rho_num.par_iter_mut())
            .enumerate()
            .with_min_len(blocks::min_len(self.x.len()))
            .for_each(|(i, (pn, rn))| {
                let [xi, zi, ui, wi] = star[i];
                let (mut sw, mut sdiv, mut sc, mut scp) = (w0, 0.0, 0.0, 0.0);
                // SAFETY (both visits): each particle is visited once, by the thread of its block;
                // list indices are within the fluid and wall arrays (`at`).
                unsafe {
                    ff.visit(i, |j, w, f, lap| {
                        let ([xj, zj, uj, wj], pj) = (at(star, j), at(p, j));
                        let dx = xi - xj;
                        let dz = zi - zj;
                        sw += w;
                        sdiv += ((ui - uj) * dx + (wi - wj) * dz) * f;
                        let cij = kc * lap;
                        sc += cij;
                        scp += cij * pj;
                    });
                    fw.visit(i, |j, w, f, lap| {
                        let dx = xi - at(wx, j);
                        let dz = zi - at(wz, j);
                        sw += w;
                        sdiv += ((ui - at(wu, j)) * dx + (wi - at(ww, j)) * dz) * f;
                        let cij = kc * lap;
                        sc += cij;
                        scp += cij * at(wp, j);
                    });
                }
                let rho_num = c.m * sw;
                *rn = rho_num;
                let div = -c.m * sdiv / c.rho0;
                let src = c.ppe_source(rho_num, div, dt, inv_dt, inv_dt2);
                *pn = if rho_num < c.rho_fs || sc <= 0.0 {
                    0.0
                } else {
                    ((scp - src) / sc).max(0.0)
                };
            });
        std::mem::swap(&mut self.p, &mut self.p_new);
    }

    /// The converged pressure step (`crate::ppe`) in place of D8–D9, then the D10 correction.
    fn converged_pressure(&mut self, dt: f64, bx: f64, bz: f64) -> Result<(), String> {
        let cv = self.converged.as_mut().expect("converged scheme");
        cv.pressure_step(
            &mut self.nl,
            ppe::Step {
                cfg: &self.cfg,
                dt,
                b: [bx, bz],
                star: &mut self.star,
                us: &mut self.us,
                ws: &mut self.ws,
                walls: ppe::Walls {
                    x: &self.wx,
                    z: &self.wz,
                    u: &self.wu,
                    w: &self.ww,
                    sum: &self.wsum,
                    body: &self.wbody,
                },
                p: &mut self.p,
                wp: &mut self.wp,
            },
        )?;
        self.correct(dt);
        Ok(())
    }

    /// Solver statistics of the converged pressure scheme (None for the explicit scheme).
    pub fn ppe_stats(&self) -> Option<PpeStats> {
        self.converged.as_ref().map(|c| c.stats)
    }

    /// D11: wall pressure from the updated fluid pressure (kernel sums reused).
    fn wall_pressure(&mut self) {
        let (p, wf) = (&self.p, &self.nl.wf);
        let (wsum, wbody) = (&self.wsum, &self.wbody);
        self.wp
            .par_iter_mut()
            .enumerate()
            .with_min_len(blocks::min_len(self.wx.len()))
            .for_each(|(k, wp)| {
                if wsum[k] > 0.0 {
                    // SAFETY: list indices are within the fluid arrays (`at`).
                    let spw: f64 = wf
                        .of(k)
                        .iter()
                        .map(|nb| unsafe { at(p, nb.j as usize) } * nb.w())
                        .sum();
                    *wp = ((spw + wbody[k]) / wsum[k]).max(0.0);
                } else {
                    *wp = 0.0;
                }
            });
    }

    /// D10 velocity correction with the symmetric pressure gradient (D3); per-particle force of
    /// the walls' pressure pairs, whose reaction is the wall part of the D13 tank force.
    fn correct(&mut self, dt: f64) {
        let c = &self.cfg;
        let (star, p) = (&self.star, &self.p);
        let (wx, wz, wp) = (&self.wx, &self.wz, &self.wp);
        let (ff, fw) = (&self.nl.ff, &self.nl.fw);
        let km = c.m / (c.rho0 * c.rho0);
        let buffer = c.buffer_zone;
        self.us
            .par_iter_mut()
            .zip(self.ws.par_iter_mut())
            .zip(self.fwx.par_iter_mut().zip(self.fwz.par_iter_mut()))
            .enumerate()
            .with_min_len(blocks::min_len(self.x.len()))
            .for_each(|(i, ((us, ws), (fwx, fwz)))| {
                let ([xi, zi, _, _], pi) = (star[i], p[i]);
                let (mut gx, mut gz) = (0.0, 0.0);
                for nb in ff.of(i) {
                    let j = nb.j as usize;
                    // SAFETY: list indices are within the fluid arrays (`at`).
                    let ([xj, zj, _, _], pj) = unsafe { (at(star, j), at(p, j)) };
                    let s = (pi + pj) * nb.f();
                    gx += s * (xi - xj);
                    gz += s * (zi - zj);
                }
                let (mut hx, mut hz) = (0.0, 0.0);
                for nb in fw.of(i) {
                    let j = nb.j as usize;
                    // SAFETY: list indices are within the wall arrays (`at`).
                    let ([xj, zj], pj) = unsafe { ([at(wx, j), at(wz, j)], at(wp, j)) };
                    let dx = xi - xj;
                    let dz = zi - zj;
                    if buffer && *us * dx + *ws * dz > 0.0 {
                        continue;
                    }
                    let s = (pi + pj) * nb.f();
                    hx += s * dx;
                    hz += s * dz;
                }
                *us -= dt * km * (gx + hx);
                *ws -= dt * km * (gz + hz);
                // reaction on the walls: + m * (grad P / rho)_wall-part
                *fwx = c.m * km * hx;
                *fwz = c.m * km * hz;
            });
    }

    /// D10 position update, D15 reflection, D13 forces, stability guard.
    ///
    /// Runs over fixed chunks of [`FINISH_CHUNK`] particles in parallel (each thread on its own
    /// block, so the arrays stay in the cache of the thread that uses them next); the chunk sums
    /// (momentum change, wall forces, counts, fastest particle) are combined in chunk order, so
    /// the result does not depend on the thread count.
    fn finish(&mut self, dt: f64, a: BaseAccel) -> Result<(), (bool, String)> {
        let c = &self.cfg;
        let n = self.x.len();
        let nchunks = n.div_ceil(FINISH_CHUNK);
        let (us, ws, fwx, fwz) = (&self.us, &self.ws, &self.fwx, &self.fwz);
        let parts: Vec<FinishPart> = self
            .x
            .par_chunks_mut(FINISH_CHUNK)
            .zip(self.z.par_chunks_mut(FINISH_CHUNK))
            .zip(
                self.u
                    .par_chunks_mut(FINISH_CHUNK)
                    .zip(self.w.par_chunks_mut(FINISH_CHUNK)),
            )
            .enumerate()
            .with_min_len(blocks::min_len(nchunks))
            .map(|(k, ((x, z), (u, w)))| {
                let i0 = k * FINISH_CHUNK;
                let r = i0..i0 + x.len();
                FinishChunk {
                    i0,
                    x,
                    z,
                    u,
                    w,
                    us: &us[r.clone()],
                    ws: &ws[r.clone()],
                    fwx: &fwx[r.clone()],
                    fwz: &fwz[r],
                }
                .finish(c, dt)
            })
            .collect();
        let mut tot = FinishPart::default();
        for p in &parts {
            if let Some(e) = &p.error {
                return Err((false, e.clone()));
            }
            tot.dpx += p.dpx;
            tot.dpz += p.dpz;
            tot.fwx += p.fwx;
            tot.fwz += p.fwz;
            tot.lost += p.lost;
            tot.reflections += p.reflections;
            if p.umax2 > tot.umax2 {
                tot.umax2 = p.umax2;
                tot.worst = p.worst;
            }
        }
        self.reflections = self.reflections.saturating_add(tot.reflections);
        let mass = c.m * (n - tot.lost) as f64;
        let b = c.breadth;
        self.force_momentum = Force {
            fx: -b * (c.m * tot.dpx / dt + mass * a.ax),
            fz: -b * (c.m * tot.dpz / dt + mass * (a.az + c.g)),
        };
        let mut fx = tot.fwx;
        if let Some(s) = &self.screens {
            fx += s.force.iter().sum::<f64>();
        }
        self.force_walls = Force {
            fx: b * fx,
            fz: b * tot.fwz,
        };
        let (umax, worst) = (tot.umax2.sqrt(), tot.worst);
        if umax > 0.0 && dt > c.cfl * c.h / umax {
            return Err((true, format!(
                "time-step limit violated: dt = {dt:.3e} s > cfl * (smoothing length) / u_max = {} * {:.4} m / {umax:.3} m/s = {:.3e} s; fluid particle {worst} at (x, z) = ({:.4}, {:.4}) m moves at {umax:.3} m/s. Reduce dt or the excitation.",
                c.cfl,
                c.h,
                c.cfl * c.h / umax,
                self.x[worst],
                self.z[worst]
            )));
        }
        Ok(())
    }
}

/// Particles per chunk of [`Solver::finish`] (fixed, so its sums are the same for any thread count).
const FINISH_CHUNK: usize = 256;

/// Sums of one chunk of [`Solver::finish`].
#[derive(Default)]
struct FinishPart {
    /// Momentum change per particle mass (m/s), summed.
    dpx: f64,
    dpz: f64,
    /// Wall pair forces per unit breadth (N/m), summed.
    fwx: f64,
    fwz: f64,
    /// Largest squared speed (m2/s2) and its particle (the first one in index order).
    umax2: f64,
    worst: usize,
    lost: usize,
    reflections: u64,
    /// The first non-finite particle of the chunk, as a message.
    error: Option<String>,
}

/// Whether a fluid particle at (x, z) has left the tank past its wall layers (only possible
/// without reflection, or through an open top and down outside a wall).
fn is_lost(c: &Config, x: f64, z: f64) -> bool {
    let d = c.lost_margin;
    x < -d || x > c.length + d || z < -d || (c.ceiling && z > c.height + d)
}

/// One chunk of [`Solver::finish`]: the particles `i0..i0 + x.len()`.
struct FinishChunk<'a> {
    /// Index of the chunk's first particle.
    i0: usize,
    /// Positions and velocities at t^n, updated in place to t^{n+1}.
    x: &'a mut [f64],
    z: &'a mut [f64],
    u: &'a mut [f64],
    w: &'a mut [f64],
    /// Corrected velocities u^{n+1} (D10) before reflection.
    us: &'a [f64],
    ws: &'a [f64],
    /// Wall pair forces on the particles (D13), per unit breadth.
    fwx: &'a [f64],
    fwz: &'a [f64],
}

impl FinishChunk<'_> {
    /// New positions and velocities in place, reflection (D15), and the chunk's sums.
    fn finish(self, c: &Config, dt: f64) -> FinishPart {
        let FinishChunk {
            i0,
            x,
            z,
            u,
            w,
            us,
            ws,
            fwx,
            fwz,
        } = self;
        let (l, hh) = (c.length, c.height);
        let mut part = FinishPart {
            fwx: fwx.iter().sum(),
            fwz: fwz.iter().sum(),
            ..FinishPart::default()
        };
        for k in 0..x.len() {
            if is_lost(c, x[k], z[k]) {
                // D15: a particle past the wall layers (no reflection) is out of the liquid for
                // good: parked where it left, at rest, out of the forces and the time-step guard.
                u[k] = 0.0;
                w[k] = 0.0;
                part.lost += 1;
                continue;
            }
            let (mut un, mut wn) = (us[k], ws[k]);
            let mut xn = x[k] + 0.5 * dt * (u[k] + un);
            let mut zn = z[k] + 0.5 * dt * (w[k] + wn);
            if !(xn.is_finite() && zn.is_finite() && un.is_finite() && wn.is_finite()) {
                part.error = Some(format!(
                    "non-finite state of fluid particle {} (x = {xn}, z = {zn}, u = {un}, w = {wn}): the step diverged",
                    i0 + k
                ));
                return part;
            }
            if !c.domain.contains(xn, zn) {
                part.error = Some(format!(
                    "fluid particle {} would move to (x, z) = ({xn:.4}, {zn:.4}) m at (u, w) = \
                     ({un:.3}, {wn:.3}) m/s, outside the simulated domain ({}): liquid thrown \
                     above 10 H over an open tank, or the step diverged",
                    i0 + k,
                    c.domain
                ));
                return part;
            }
            if c.reflection {
                let mut hit = false;
                if xn < 0.0 {
                    xn = (-xn).min(0.5 * l);
                    un = un.abs();
                    hit = true;
                } else if xn > l {
                    xn = (2.0 * l - xn).max(0.5 * l);
                    un = -un.abs();
                    hit = true;
                }
                if zn < 0.0 {
                    zn = (-zn).min(0.5 * hh);
                    wn = wn.abs();
                    hit = true;
                } else if c.ceiling && zn > hh {
                    zn = (2.0 * hh - zn).max(0.5 * hh);
                    wn = -wn.abs();
                    hit = true;
                }
                if hit {
                    part.reflections += 1;
                }
            }
            part.dpx += un - u[k];
            part.dpz += wn - w[k];
            let s2 = un * un + wn * wn;
            if s2 > part.umax2 {
                part.umax2 = s2;
                part.worst = i0 + k;
            }
            x[k] = xn;
            z[k] = zn;
            u[k] = un;
            w[k] = wn;
        }
        part
    }
}

/// Morison force per unit height and breadth of one screen ghost (D12):
/// `1/2 Cl rho |U_s| U_s + Cm rho A_s a_s`.
#[inline]
fn screen_force(cl: f64, cm: f64, area: f64, rho0: f64, ug: f64, acc: f64) -> f64 {
    0.5 * cl * rho0 * ug.abs() * ug + cm * rho0 * area * acc
}

/// Screen-kernel weights W_sf(h_s) of one fluid particle (dx from the screen, height z) and the
/// consecutive ghosts lo, lo + 1, … at heights (g + 1/2) dzg, one per element of `out`.
fn ghost_weights(kernel: &Wendland, dx: f64, z: f64, dzg: f64, lo: usize, out: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU supports AVX (checked just above).
        unsafe { ghost_weights_avx(kernel, dx, z, dzg, lo, out) };
        return;
    }
    ghost_weights_generic(kernel, dx, z, dzg, lo, out);
}

/// [`ghost_weights_generic`] compiled with AVX (correctly rounded sqrt: the same bits).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn ghost_weights_avx(
    kernel: &Wendland,
    dx: f64,
    z: f64,
    dzg: f64,
    lo: usize,
    out: &mut [f64],
) {
    ghost_weights_generic(kernel, dx, z, dzg, lo, out);
}

#[inline(always)]
fn ghost_weights_generic(kernel: &Wendland, dx: f64, z: f64, dzg: f64, lo: usize, out: &mut [f64]) {
    for (k, w) in out.iter_mut().enumerate() {
        let dz = z - ((lo + k) as f64 + 0.5) * dzg;
        *w = kernel.w_select((dx * dx + dz * dz).sqrt());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// D14 by brute force: the whole column summed at every 0.05 h grid point from one support
    /// above the column top down.
    fn elevation_fine_scan(s: &Solver, xp: f64) -> f64 {
        let k = &s.cfg.kernel;
        let reach = k.support();
        let col: Vec<(f64, f64)> = (0..s.x.len())
            .filter(|&i| (s.x[i] - xp).abs() < reach)
            .map(|i| (s.x[i] - xp, s.z[i]))
            .collect();
        let Some(ztop) = col.iter().map(|c| c.1).reduce(f64::max) else {
            return -s.cfg.depth;
        };
        let density = |zq: f64| {
            s.cfg.m
                * col
                    .iter()
                    .map(|&(dx, z)| k.w((dx * dx + (z - zq) * (z - zq)).sqrt()))
                    .sum::<f64>()
        };
        let (target, step) = (0.5 * s.cfg.rho0, 0.05 * s.cfg.h);
        let mut zq = ztop + reach;
        let mut prev = density(zq);
        while zq > -reach {
            let z = zq - step;
            let d = density(z);
            if d >= target {
                return z + (target - d) / (prev - d) * step - s.cfg.depth;
            }
            prev = d;
            zq = z;
        }
        -s.cfg.depth
    }

    /// D14: the windowed probe sums find the same surface as summing the whole column at every
    /// grid point, on a breaking resonant wave (T3 at dp = 14 mm, X0/L = 0.02: steep crests, splashes
    /// at the walls), at 97 positions across the tank and 4 instants.
    #[test]
    fn probe_scan_matches_the_full_grid_scan() {
        let mut sc = Scene::default();
        sc.numerics.dp = 0.014;
        sc.numerics.dt = 1e-3;
        let mut s = Solver::new(&sc).unwrap();
        let (l, h, g) = (sc.tank.length, sc.tank.depth, sc.liquid.g);
        let w1 = tld_cosim::mech::natural_frequency(1, l, h, g);
        let x0 = 0.02 * l;
        let mut checked = 0;
        for stop in [2.0, 4.0, 6.0, 8.0] {
            while s.time() < stop {
                let a = BaseAccel {
                    ax: -x0 * w1 * w1 * (w1 * s.time()).sin(),
                    az: 0.0,
                };
                s.advance(1e-3, a).unwrap();
            }
            for n in 0..=96 {
                let xp = l * n as f64 / 96.0;
                let (fast, full) = (s.raw_elevation_at(xp), elevation_fine_scan(&s, xp));
                assert!(
                    (fast - full).abs() <= 1e-9 * (1.0 + full.abs()),
                    "t = {stop} s, x = {xp}: {fast} vs {full}"
                );
                checked += 1;
            }
        }
        assert_eq!(checked, 4 * 97);
    }

    /// D15: without reflection a particle thrown out of the tank is lost — parked, counted by
    /// `fluid_inside`, out of the tank force — and the run goes on (it used to fall forever until
    /// its speed broke the time-step guard, stopping the whole simulation).
    #[test]
    fn a_lost_particle_is_parked_not_fatal() {
        let mut sc = Scene::default();
        sc.tank.length = 0.2;
        sc.tank.depth = 0.05;
        sc.tank.height = 0.15;
        sc.tank.breadth = 1.0;
        sc.numerics.dp = 0.01;
        sc.containment.reflection = false;
        sc.probes.x.clear();
        let mut s = Solver::new(&sc).unwrap();
        let n = s.n_fluid();
        // throw the top-right particle out through the right wall and down
        let k = (0..n)
            .max_by(|&a, &b| (s.x[a] + s.z[a]).total_cmp(&(s.x[b] + s.z[b])))
            .unwrap();
        s.x[k] = sc.tank.length + 0.05;
        s.u[k] = 1.0;
        s.w[k] = -1.0;
        let dt = s.dt();
        let rest = BaseAccel { ax: 0.0, az: 0.0 };
        let mut fz = 0.0;
        let steps = (3.0 / dt).round() as usize;
        for step in 0..steps {
            s.step(dt, rest).unwrap();
            if step >= steps / 2 {
                fz += s.force().fz;
            }
        }
        let fz = fz / (steps - steps / 2) as f64;
        assert!(s.x[k] > sc.tank.length + s.cfg.lost_margin);
        assert!(
            s.z[k].is_finite() && s.z[k] > -1.0,
            "parked, not falling: z = {}",
            s.z[k]
        );
        assert_eq!(s.fluid_inside(), (n - 1) as f64 / n as f64);
        // the tank carries the weight of the particles that stayed (fluid-momentum force, D13)
        let weight = s.cfg.m * (n - 1) as f64 * s.cfg.g * s.cfg.breadth;
        assert!((fz + weight).abs() < 0.01 * weight, "Fz {fz} vs -{weight}");
    }
}
