//! The explicit ISPH solver of a scene: its particles ([`crate::fluid`]), neighbour lists and
//! effects ([`crate::screens`], [`crate::containment`], [`crate::probes`]), the step grid of
//! [`Solver::advance`] with its refinement at the time-step limit, and the step assembled from
//! the passes of [`crate::step`] (docs/model.md#one-time-step).

use crate::blocks::{self, ThreadPolicy};
use crate::clock::StepClock;
use crate::containment::Containment;
use crate::fluid::{FluidState, StepScratch, WallParticles};
use crate::lattice::Lattice;
use crate::memory::{self, OutOfMemory, BYTES_PER_FLUID, BYTES_PER_WALL};
use crate::neighbours::{BuildError, Neighbours, Records};
use crate::params::Parameters;
use crate::ppe::{self, Converged, PpeStats};
use crate::probes::{self, StillLevel};
use crate::scene::{ForceMethod, PressureScheme, Scene, SceneErrors, SceneProblem};
use crate::screens::Screens;
use crate::start::{self, Settled, StoredStart, SETTLE_DAMPING};
use crate::state::SolverState;
use crate::step::{self, finish::Stretch, BodyForce};
use crate::tank::{BaseAccel, Force, TankForces};
use std::fmt;
use std::sync::Arc;

/// Why a step failed: bad input, numerical blow-up or a time-step limit violation
/// (docs/model.md#time-step).
#[derive(Clone, Debug, PartialEq)]
pub struct StepError {
    /// Simulated time at the start of the failed step (s).
    pub time: f64,
    /// What happened, where and why.
    pub message: String,
    /// True when the step broke the limit dt <= cfl h / u_max (a smaller step may succeed).
    pub time_step_limit: bool,
}

/// How many times [`Solver::advance`] may halve its internal step when the time-step limit trips.
pub const MAX_REFINEMENTS: u32 = 3;

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "at t = {:.6} s: {}", self.time, self.message)
    }
}

impl std::error::Error for StepError {}

/// The explicit ISPH TLD solver: particles, neighbour lists and the effects of its scene.
pub struct Solver {
    /// Numerical and physical parameters.
    params: Parameters,
    /// The fluid particles at the current time level.
    fluid: FluidState,
    /// The wall particles.
    walls: WallParticles,
    /// Per-particle scratch of a step.
    scratch: StepScratch,
    /// Neighbour lists of the last step (built at the predicted positions).
    nl: Neighbours,
    /// The screens (None without screens: no screen stage).
    screens: Option<Screens>,
    /// Containment: reflection, lid, lost particles.
    containment: Containment,
    /// Buffer zone of the correction (scene `containment.buffer_zone`).
    buffer_zone: bool,
    /// Probe positions (m).
    probes: Vec<f64>,
    /// The equilibrium arrangement at rest that zeroes the probes
    /// (docs/model.md#d14-wave-height-probes).
    still: StillLevel,
    /// The probes' columns, kept for [`Solver::probe_elevations_into`].
    columns: probes::Columns,
    /// The particles that may be in the probes' columns, for [`Solver::probe_elevations_into`].
    probe_candidates: probes::Candidates,
    /// The converged pressure stage (scene `numerics.pressure = "converged"`), else None: the
    /// explicit pressure update of [`crate::step::pressure`].
    converged: Option<Box<Converged>>,
    /// The tank forces of the last step.
    forces: TankForces,
    /// The interior at the last explicit step's x* (None before the first step, with the
    /// converged scheme, or with no interior particle).
    interior: Option<step::pressure::Interior>,
    /// Reference of the volume hold (docs/model.md#volume-hold-of-the-explicit-scheme):
    /// the mean interior kernel-summation density of the start arrangement (kg/m3), with the
    /// explicit scheme only.
    interior_reference: Option<f64>,
    /// Simulated time (s): the end of the last completed internal step.
    time: f64,
    /// Internal steps taken.
    steps: u64,
    /// Particle reflections so far.
    reflections: u64,
    /// Refinement events of [`Solver::advance`].
    refinements: u64,
    /// Position on the step grid of `advance` and its pending partial step (state).
    clock: StepClock,
    /// Reused snapshot of the state at the start of `advance` (step refinement).
    snapshot: Option<SolverState>,
    /// What the last step of an `advance` gathered for the next call and the probes.
    handoff: step::handoff::Handoff,
    /// How many of the pool's threads the steps use (timing only, never a number).
    threads: blocks::StepThreads,
}

/// The scene error of a failed settling run.
fn settle_failed(e: &StepError) -> SceneErrors {
    SceneErrors(vec![SceneProblem {
        field: "initial.settle".into(),
        reason: format!("the settling run failed: {e}"),
    }])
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
        s.forces = s.forces_at_rest();
        let what = "the fluid particles";
        let xc = memory::copy(&s.fluid.x, what).map_err(out_of_memory)?;
        let zc = memory::copy(&s.fluid.z, what).map_err(out_of_memory)?;
        s.rebuild_neighbours(&xc, &zc).map_err(built)?;
        let settle = scene.initial.settle_time(scene.numerics.pressure);
        if settle > 0.0 {
            let st = Solver::settled(&scene, settle).map_err(|e| settle_failed(&e))?;
            s.start_from(&st).map_err(built)?;
        }
        let (p, f) = (&s.params, &s.fluid);
        s.still = StillLevel::new(&f.x, &f.z, &s.probes, p.summation());
        if s.converged.is_none() {
            let (ff, fw) = (&s.nl.ff, &s.nl.fw);
            s.interior_reference = step::pressure::interior_density_mean(p, ff, fw, f.len());
        }
        // only the converged pressure step reads the directed fluid–fluid list from here on
        s.nl.keep_directed_ff(s.converged.is_some());
        Ok(s)
    }

    /// The solver of a validated scene at rest, every array allocated fallibly (the neighbour
    /// lists not built yet).
    fn allocate(scene: &Scene) -> Result<Solver, BuildError> {
        let lat = Lattice::new(scene)?;
        let params = Parameters::new(scene, &lat);
        let (rho0, g) = (params.rest_density, params.gravity);
        let fluid = FluidState::at_rest(&lat, rho0, g, params.still_depth)?;
        let walls = WallParticles::new(&lat)?;
        let screens = Screens::of(scene, &lat, params.smoothing_length)?;
        // the walls lie inside the domain by construction (`Scene::domain`)
        let nl = Neighbours::new(
            fluid.len(),
            (&walls.x, &walls.z),
            &params.kernel,
            &params.domain,
        )?;
        let mut s = Solver {
            screens,
            containment: Containment::new(scene, params.kernel.support()),
            buffer_zone: scene.containment.buffer_zone,
            probes: scene
                .probes
                .x
                .iter()
                .map(|f| f * scene.tank.length)
                .collect(),
            still: StillLevel::empty(),
            columns: probes::Columns::default(),
            probe_candidates: probes::Candidates::default(),
            converged: match scene.numerics.pressure {
                PressureScheme::Converged => Some(Box::new(Converged::new(
                    &scene.numerics.converged,
                    &params.kernel,
                    scene.numerics.dp,
                    fluid.len(),
                    walls.len(),
                )?)),
                PressureScheme::Explicit => None,
            },
            scratch: StepScratch::new(fluid.len())?,
            fluid,
            walls,
            nl,
            forces: TankForces::default(),
            interior: None,
            interior_reference: None,
            time: 0.0,
            steps: 0,
            reflections: 0,
            refinements: 0,
            clock: StepClock::default(),
            snapshot: None,
            handoff: step::handoff::Handoff::default(),
            threads: blocks::StepThreads::from_env(),
            params,
        };
        // the snapshot of `advance`'s step refinement, allocated now rather than at the first step
        s.snapshot = Some(s.try_state()?);
        s.handoff = step::handoff::Handoff::new(s.try_state()?);
        Ok(s)
    }

    /// The settled liquid of `scene` (resolved and validated) after `duration` s of the
    /// settling run (module `start`), from the process's cache or by a settling run of the
    /// scene's liquid alone.
    fn settled(scene: &Scene, duration: f64) -> Result<Arc<Settled>, StepError> {
        let (key, bare) = start::key(scene, duration);
        if let Some(hit) = start::lookup(key) {
            return Ok(hit);
        }
        let mut s = Solver::new(&bare).map_err(|e| StepError {
            time: 0.0,
            message: e.to_string(),
            time_step_limit: false,
        })?;
        // the explicit scheme settles with its volume hold to the lattice's interior density, so
        // the settled liquid keeps the scene's depth (docs/model.md#settled-start-initialsettle)
        let dt = s.params.time_step;
        let keep = (-dt / SETTLE_DAMPING).exp();
        for _ in 0..(duration / dt).round() as u64 {
            s.step(dt, BaseAccel::default())?;
            s.fluid
                .u
                .iter_mut()
                .chain(s.fluid.w.iter_mut())
                .for_each(|v| *v *= keep);
        }
        let (xc, zc) = s.nl.candidate_positions();
        let (candidate_x, candidate_z) = (xc.to_vec(), zc.to_vec());
        let mut fluid = s.fluid;
        fluid.u.fill(0.0);
        fluid.w.fill(0.0);
        Ok(start::remember(
            key,
            Settled {
                fluid,
                candidate_x,
                candidate_z,
            },
        ))
    }

    /// The equilibrium start of `scene` as a file ([`StoredStart`]): its settled liquid, from
    /// the process's cache or by the settling run [`Solver::new`] would make. None when the scene
    /// starts from the lattice (no settle). [`crate::start::load`] gives it back to a later
    /// process.
    pub fn stored_start(scene: &Scene) -> Result<Option<StoredStart>, SceneErrors> {
        let scene = scene.resolved()?;
        scene.validate()?;
        let duration = scene.initial.settle_time(scene.numerics.pressure);
        if duration <= 0.0 {
            return Ok(None);
        }
        let st = Solver::settled(&scene, duration).map_err(|e| settle_failed(&e))?;
        let (_, bare) = start::key(&scene, duration);
        Ok(Some(StoredStart::new(&bare, duration, &st)))
    }

    /// Start from a settled liquid: its positions and pressures, at rest, t = 0.
    fn start_from(&mut self, st: &Settled) -> Result<(), BuildError> {
        // the settled liquid is at rest: its velocities are zero
        self.fluid.copy_from(&st.fluid);
        self.rebuild_neighbours(&st.candidate_x, &st.candidate_z)
    }

    /// Both tank-force estimates of the liquid at rest: Fx = 0, Fz = −(liquid weight)
    /// (docs/model.md#d13-tank-force).
    fn forces_at_rest(&self) -> TankForces {
        TankForces::at_rest(self.total_mass() * self.params.gravity * self.params.breadth)
    }

    /// Rebuild the candidate lists at (xc, zc) and the neighbour lists at the stored predicted
    /// positions (after a state restore).
    fn rebuild_neighbours(&mut self, xc: &[f64], zc: &[f64]) -> Result<(), BuildError> {
        let k = &self.params.kernel;
        self.nl
            .rebuild_candidates(xc, zc, &self.walls.x, &self.walls.z, k)?;
        let eta2 = self.params.laplacian_eta2;
        self.refresh_neighbours(None, Records::Now { eta2 })?;
        self.nl.compact_all();
        Ok(())
    }

    /// Neighbour lists and pair quantities at the predicted positions x* (candidate lists
    /// rebuilt only when a particle moved more than half the skin); `packed` and `records` as
    /// in [`Neighbours::build`].
    fn refresh_neighbours(
        &mut self,
        packed: Option<bool>,
        records: Records,
    ) -> Result<(), BuildError> {
        self.nl.build(
            packed,
            &self.fluid.predicted_x,
            &self.fluid.predicted_z,
            &self.walls.x,
            &self.walls.z,
            &self.params.kernel,
            records,
        )
    }

    /// Mean kernel-summation density of the interior particles at the intermediate positions of
    /// the last step, over rho0 times the full-lattice kernel sum (docs/model.md#d1-kernel): 1 for
    /// an interior at the start lattice's spacing. None before the first step and with the
    /// converged pressure scheme.
    pub fn interior_density_ratio(&self) -> Option<f64> {
        let p = &self.params;
        self.interior
            .map(|i| i.density / (p.rest_density * p.lattice_sum))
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
        self.params.time_step
    }

    /// Number of fluid particles.
    pub fn n_fluid(&self) -> usize {
        self.fluid.len()
    }

    /// Number of wall (dummy) particles, lid included.
    pub fn n_wall(&self) -> usize {
        self.walls.len()
    }

    /// Number of screen ghost particles (0 without screens).
    pub fn n_screen(&self) -> usize {
        self.screens.as_ref().map_or(0, Screens::n_ghosts)
    }

    /// Mass of one fluid particle per unit breadth (kg/m).
    pub fn particle_mass(&self) -> f64 {
        self.params.particle_mass
    }

    /// Smoothing length h (m).
    pub fn smoothing_length(&self) -> f64 {
        self.params.smoothing_length
    }

    /// Total liquid mass per unit breadth (kg/m).
    pub fn total_mass(&self) -> f64 {
        self.params.particle_mass * self.fluid.len() as f64
    }

    /// Liquid mass m_w = rho L h b (kg).
    pub fn liquid_mass(&self) -> f64 {
        self.total_mass() * self.params.breadth
    }

    /// Fluid positions (x, z) in m.
    pub fn positions(&self) -> (&[f64], &[f64]) {
        (&self.fluid.x, &self.fluid.z)
    }

    /// Fluid velocities relative to the tank (u, w) in m/s.
    pub fn velocities(&self) -> (&[f64], &[f64]) {
        (&self.fluid.u, &self.fluid.w)
    }

    /// Fluid pressures (Pa).
    pub fn pressures(&self) -> &[f64] {
        &self.fluid.pressure
    }

    /// Wall particle positions (x, z) and their pressures of the last step (Pa).
    pub fn walls(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.walls.x, &self.walls.z, &self.walls.pressure)
    }

    /// Tank force (N) by the scene's method (docs/model.md#d13-tank-force).
    pub fn force(&self) -> Force {
        match self.params.force_method {
            ForceMethod::Momentum => self.forces.momentum,
            ForceMethod::Walls => self.forces.walls,
        }
    }

    /// Tank force from the change of fluid momentum (docs/model.md#d13-tank-force, the
    /// cross-check form, eq. 6.24–6.25), N.
    pub fn force_momentum(&self) -> Force {
        self.forces.momentum
    }

    /// Tank force from the fluid–wall pair pressure forces plus the screen reactions
    /// (docs/model.md#d13-tank-force), N.
    pub fn force_walls(&self) -> Force {
        self.forces.walls
    }

    /// Horizontal force of each screen on the tank in the last step (N, times b).
    pub fn screen_forces(&self) -> Vec<f64> {
        self.screens.as_ref().map_or(Vec::new(), |s| {
            s.force.iter().map(|f| f * self.params.breadth).collect()
        })
    }

    /// Number of particle reflections (docs/model.md#d15-containment) so far.
    pub fn reflections(&self) -> u64 {
        self.reflections
    }

    /// Fraction of fluid particles inside the tank (containment health): between its walls and
    /// below their top, 0 <= x <= L and 0 <= z <= H, with or without a lid (liquid above the wall
    /// top of an open tank, spray or liquid thrown out, is not inside).
    pub fn fluid_inside(&self) -> f64 {
        let (l, top) = (self.params.tank_length, self.params.tank_height);
        let inside = self
            .fluid
            .x
            .iter()
            .zip(&self.fluid.z)
            .filter(|(&x, &z)| (0.0..=l).contains(&x) && (0.0..=top).contains(&z))
            .count();
        inside as f64 / self.fluid.len() as f64
    }

    /// Kinetic energy of the liquid relative to the tank (J, times b).
    pub fn kinetic_energy(&self) -> f64 {
        let f = &self.fluid;
        let s: f64 = f.u.iter().zip(&f.w).map(|(u, w)| u * u + w * w).sum();
        0.5 * self.params.particle_mass * s * self.params.breadth
    }

    /// Maximum particle speed relative to the tank (m/s).
    pub fn max_speed(&self) -> f64 {
        let f = &self.fluid;
        f.u.iter()
            .zip(&f.w)
            .map(|(u, w)| u * u + w * w)
            .fold(0.0, f64::max)
            .sqrt()
    }

    /// Probe positions (m).
    pub fn probe_positions(&self) -> &[f64] {
        &self.probes
    }

    /// Free-surface elevation at each probe (docs/model.md#d14-wave-height-probes), m,
    /// measured from the still level of the scene at rest (as a gauge is zeroed at still
    /// water): 0 at rest.
    pub fn probe_elevations(&self) -> Vec<f64> {
        let (sum, f) = (self.params.summation(), &self.fluid);
        let mut eta = vec![0.0; self.probes.len()];
        probes::Columns::default().surface_heights(
            &f.x,
            &f.z,
            &self.probes,
            sum,
            self.still.zeroed(&mut eta),
        );
        eta
    }

    /// [`Solver::probe_elevations`] into `eta` (cleared first), with column buffers and the
    /// probes' candidate lists the solver keeps (docs/model.md#d14-wave-height-probes): the
    /// same values from the particles that may be in the columns only, and once the buffers
    /// and `eta` have grown to size, reading the wave heights allocates nothing (what the FMU's
    /// doStep calls).
    pub fn probe_elevations_into(&mut self, eta: &mut Vec<f64>) {
        let (sum, f) = (self.params.summation(), &self.fluid);
        eta.clear();
        eta.resize(self.probes.len(), 0.0);
        self.columns.surface_heights_from(
            &mut self.probe_candidates,
            (&f.x, &f.z),
            &self.probes,
            sum,
            self.still.zeroed(eta),
        );
    }

    /// Builds of the probes' candidate lists by [`Solver::probe_elevations_into`] so far.
    pub fn probe_candidate_builds(&self) -> u64 {
        self.probe_candidates.builds()
    }

    /// Raw free-surface elevation at each probe: the surface height minus the nominal depth h,
    /// without the still-level zero (at rest it reads the discrete still level, a fraction of
    /// dp below 0).
    pub fn probe_elevations_raw(&self) -> Vec<f64> {
        self.probes
            .iter()
            .map(|&xp| self.raw_elevation_at(xp))
            .collect()
    }

    /// Free-surface height above the floor at x = xp (m; 0 for a dry column).
    fn surface_height(&self, xp: f64) -> f64 {
        let (sum, f) = (self.params.summation(), &self.fluid);
        probes::surface_height(&f.x, &f.z, xp, sum).unwrap_or(0.0)
    }

    /// Free-surface elevation at x = xp (m, docs/model.md#d14-wave-height-probes) above the
    /// still level of the scene at rest.
    pub fn elevation_at(&self, xp: f64) -> f64 {
        let still = self.still.height_at(xp, self.params.summation());
        self.surface_height(xp) - still
    }

    /// Raw free-surface elevation at x = xp: the highest z where sum_j m W(xp, z) >= 0.5 rho0,
    /// linearly interpolated, minus the nominal depth h (−h for a dry column).
    pub fn raw_elevation_at(&self, xp: f64) -> f64 {
        self.surface_height(xp) - self.params.still_depth
    }

    /// Raw elevation of the still surface at x = xp (m): the level, relative to the nominal
    /// depth h, that [`Solver::elevation_at`] is measured from.
    pub fn still_level_at(&self, xp: f64) -> f64 {
        let still = self.still.height_at(xp, self.params.summation());
        still - self.params.still_depth
    }

    /// Solver statistics of the converged pressure scheme (None for the explicit scheme).
    pub fn ppe_stats(&self) -> Option<PpeStats> {
        self.converged.as_ref().map(|c| c.stats)
    }

    /// Capture the dynamic state (infallible form of [`Solver::try_state`]; panics if the
    /// memory is refused).
    pub fn state(&self) -> SolverState {
        self.try_state()
            .unwrap_or_else(|e| panic!("solver state: {e}"))
    }

    /// Capture the dynamic state, its arrays allocated fallibly.
    pub fn try_state(&self) -> Result<SolverState, OutOfMemory> {
        let ns = self.screens.as_ref().map_or(0, |s| s.ghost_velocity.len());
        let mut st = SolverState::with_capacity(self.fluid.len(), ns, self.params.domain)?;
        self.state_into(&mut st);
        Ok(st)
    }

    /// Capture the dynamic state into `st`, reusing its buffers (no allocation once sized).
    fn state_into(&self, st: &mut SolverState) {
        st.capture_particles(&self.fluid, self.nl.candidate_positions());
        self.state_besides_particles_into(st);
    }

    /// [`Solver::state_into`] but for the per-particle arrays.
    fn state_besides_particles_into(&self, st: &mut SolverState) {
        st.time = self.time;
        st.steps = self.steps;
        st.reflections = self.reflections;
        st.clock = self.clock;
        st.forces = self.forces;
        st.domain = self.params.domain;
        match &self.screens {
            Some(s) => {
                st.screen_velocity_known = s.have_previous;
                st.screen_velocity.clone_from(&s.ghost_velocity);
            }
            None => {
                st.screen_velocity_known = false;
                st.screen_velocity.clear();
            }
        }
    }

    /// Restore a state captured from a solver of the same scene. The state is checked first
    /// (sizes, this solver's domain, [`SolverState::check`]): a refused state changes nothing.
    pub fn set_state(&mut self, st: &SolverState) -> Result<(), String> {
        let ns = self.screens.as_ref().map_or(0, |s| s.ghost_velocity.len());
        let (n, dt) = (self.fluid.len(), self.params.time_step);
        st.check_for(n, ns, &self.params.domain, dt, self.converged.is_none())?;
        self.handoff.forget();
        self.time = st.time;
        self.clock = st.clock;
        self.steps = st.steps;
        self.reflections = st.reflections;
        self.forces = st.forces;
        self.fluid.copy_from(&st.fluid);
        if let Some(s) = self.screens.as_mut() {
            s.ghost_velocity.copy_from_slice(&st.screen_velocity);
            s.have_previous = st.screen_velocity_known;
        }
        self.rebuild_neighbours(&st.candidate_x, &st.candidate_z)
            .map_err(|e| e.to_string())
    }
    /// Advance by `duration` seconds (> 0) of the caller's time with the acceleration `a` held
    /// over them, on the solver's own step grid (module `clock`): every internal step of
    /// exactly dt whose end the call reaches is taken, each driven by the time average of the
    /// held accelerations over it; a remainder shorter than dt stays pending for the next call.
    /// Returns the number of internal steps completed (0 when the call ends inside the pending
    /// step: the state and its outputs are unchanged). [`Solver::time`] is then the time of the
    /// last completed step, less than dt behind the caller's ([`Solver::reached`]).
    ///
    /// When a step breaks the time-step limit (docs/model.md#time-step: dt <= cfl h / u_max, e.g. a splash at
    /// resonance) the call's internal steps are all redone from the call's initial state, each
    /// split in two, up to [`MAX_REFINEMENTS`] times; [`Solver::refinements`] counts these
    /// events. The limit is never exceeded silently: if the finest split still breaks it, the
    /// error is returned.
    ///
    /// A failed call changes nothing: whatever the error (the time-step limit, a particle
    /// leaving the simulated domain), the solver is put back to the call's initial state
    /// (particles, time, forces, grid position and pending step), so [`Solver::try_state`]
    /// after it is that state, one [`Solver::set_state`] accepts.
    ///
    /// The call's last step gathers the next call's snapshot in its finishing pass (module
    /// `step::handoff`), so a call that follows another copies no particle arrays of its own.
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
        let dt = self.params.time_step;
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
        if self.handoff.take_snapshot(&mut snapshot) {
            self.state_besides_particles_into(&mut snapshot);
        } else {
            self.state_into(&mut snapshot);
        }
        let gather = step::handoff::Gather { snapshot: true };
        let k0 = self.clock.k;
        let mut result: Result<(), StepError> = Ok(());
        for refine in 0..=MAX_REFINEMENTS {
            let split = 1u64 << refine;
            let sub = dt / split as f64;
            result = (0..plan.steps).try_for_each(|j| {
                let aj = if j == 0 { plan.first } else { a };
                for s in 0..split {
                    let last = j + 1 == plan.steps && s + 1 == split;
                    let g = if last {
                        gather
                    } else {
                        step::handoff::Gather::NOTHING
                    };
                    self.step_on_grid(sub, aj, g)?;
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
        if let Err(e) = &mut result {
            // back to the call's start (a restore that failed inside the loop is retried)
            if let Err(message) = self.set_state(&snapshot) {
                e.message = format!("{}; restoring the start of the step: {message}", e.message);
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
        self.clock.steps_for(duration, self.params.time_step)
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
        self.step_on_grid(dt, a, step::handoff::Gather::NOTHING)?;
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
    /// the width the thread choice gives (`blocks`), its finishing pass gathering what `gather`
    /// asks for (module `step::handoff`).
    fn step_on_grid(
        &mut self,
        dt: f64,
        a: BaseAccel,
        gather: step::handoff::Gather,
    ) -> Result<(), StepError> {
        let mut threads = std::mem::replace(
            &mut self.threads,
            blocks::StepThreads::new(ThreadPolicy::All),
        );
        let r = threads.step(|| self.step_at_width(dt, a, gather));
        self.threads = threads;
        r
    }

    /// [`Solver::step_on_grid`] inside the width of its thread choice.
    fn step_at_width(
        &mut self,
        dt: f64,
        a: BaseAccel,
        gather: step::handoff::Gather,
    ) -> Result<(), StepError> {
        self.handoff.forget();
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
        // body force per unit mass in the tank frame (docs/model.md#d5-prediction)
        let body = BodyForce {
            x: -a.ax,
            z: -self.params.gravity - a.az,
        };
        self.stage_screens_and_viscous(dt)
            .map_err(|e| fail(e.into()))?;
        let moved = self.predict(dt, body);
        // the explicit step's pressure pass evaluates the pair records (`explicit_pressure`)
        let records = match self.converged {
            Some(_) => Records::Now {
                eta2: self.params.laplacian_eta2,
            },
            None => Records::InFirstPass,
        };
        self.refresh_neighbours(Some(moved), records)
            .map_err(|e| fail(e.to_string()))?;
        if self.converged.is_some() {
            self.walls_from_prediction(dt, body);
            self.converged_pressure(dt, body).map_err(fail)?;
            let (predicted, pressure) = (&self.scratch.predicted, &self.fluid.pressure);
            self.nl.scatter_ff(&step::correct::GradientPairs {
                predicted,
                pressure,
            });
        } else {
            self.explicit_pressure(dt, body);
        }
        // both are set with the explicit scheme only
        let stretch = match (self.interior, self.interior_reference) {
            (Some(i), Some(reference)) => Stretch {
                rate: self.params.volume_stretch(dt, i.density, reference),
                anchor: i.lowest,
            },
            _ => Stretch::NONE,
        };
        // the converged scheme's shifting moves the particles after the finishing pass; on one
        // thread the copy at the next call's start is the cheaper snapshot (docs/performance.md)
        let gather = match self.converged {
            None => step::handoff::Gather {
                snapshot: gather.snapshot && blocks::width() > 1,
            },
            Some(_) => step::handoff::Gather::NOTHING,
        };
        self.finish(dt, a, stretch, gather).map_err(|e| StepError {
            time: t,
            message: e.message,
            time_step_limit: e.time_step_limit,
        })?;
        if let Some(cv) = &self.converged {
            let f = &mut self.fluid;
            let shift = ppe::Shift {
                params: &self.params,
                containment: &self.containment,
                dt,
                predicted: &self.scratch.predicted,
                wx: &self.walls.x,
                wz: &self.walls.z,
                x: &mut f.x,
                z: &mut f.z,
                u: &f.u,
                w: &f.w,
            };
            cv.shift(&self.nl, shift);
        }
        self.time += dt;
        // saturating: a restored state may carry any count
        self.steps = self.steps.saturating_add(1);
        self.handoff.completed();
        Ok(())
    }

    /// The screens' stage (ghost velocities, Morison forces and their reaction on the fluid) and
    /// the viscous pair sums of the prediction, side by side: neither reads the other.
    fn stage_screens_and_viscous(&mut self, dt: f64) -> Result<(), OutOfMemory> {
        let (fluid, p) = (&self.fluid, &self.params);
        let accel = &mut self.scratch.screen_accel_x;
        let mut stage = |s: &mut Screens| s.stage(fluid, p, dt, accel);
        let viscous = step::predict::Viscous {
            u: &fluid.u,
            w: &fluid.w,
        };
        match (self.screens.as_mut(), p.viscosity > 0.0) {
            (Some(s), true) => self.nl.scatter_ff_beside(&viscous, |_| stage(s)),
            (Some(s), false) => stage(s),
            (None, true) => {
                self.nl.scatter_ff(&viscous);
                Ok(())
            }
            (None, false) => Ok(()),
        }
    }

    /// The prediction pass in the variant of the scene's effects (viscosity, screens), with
    /// the positions packed for the neighbour lists: true when they need new candidates. Reads
    /// the screens' reaction and the viscous pair sums of [`Solver::stage_screens_and_viscous`],
    /// which runs just before it.
    fn predict(&mut self, dt: f64, body: BodyForce) -> bool {
        let (ff, moves) = self.nl.for_prediction(&self.params.kernel);
        let (p, fluid) = (&self.params, &mut self.fluid);
        let (accel, out) = (
            &self.scratch.screen_accel_x,
            &mut self.scratch.predicted[..],
        );
        let pass = match (p.viscosity > 0.0, self.screens.is_some()) {
            (true, true) => step::predict::predict::<true, true>,
            (true, false) => step::predict::predict::<true, false>,
            (false, true) => step::predict::predict::<false, true>,
            (false, false) => step::predict::predict::<false, false>,
        };
        pass(p, fluid, ff, moves, accel, dt, body, out)
    }

    /// Wall velocities from the prediction and wall pressures from P^n.
    fn walls_from_prediction(&mut self, dt: f64, body: BodyForce) {
        let (p, predicted) = (&self.params, &self.scratch.predicted);
        let [_, _, wf] = self.nl.fused();
        let pressure = &self.fluid.pressure;
        step::walls::velocity_and_pressure(p, dt, body, predicted, pressure, &mut self.walls, &wf);
    }

    /// The walls from the prediction, the explicit pressure update, then the walls from P^{n+1};
    /// each pass over the fluid–fluid pairs beside the walls' pass that it does not read (the
    /// pressure pass's pairs beside the walls from the prediction, the correction's pairs beside
    /// the walls from P^{n+1}).
    fn explicit_pressure(&mut self, dt: f64, body: BodyForce) {
        let (p, predicted) = (&self.params, &self.scratch.predicted);
        {
            let pressure = &self.fluid.pressure;
            let pairs = step::pressure::PressurePairs::new(p, predicted, pressure);
            let walls = &mut self.walls;
            let kernel = (&p.kernel, p.laplacian_eta2);
            self.nl.scatter_ff_evaluating_beside(&pairs, kernel, |wf| {
                let wf = wf.fused();
                step::walls::velocity_and_pressure(p, dt, body, predicted, pressure, walls, &wf);
            });
            let (fw, ff) = self.nl.fw_with_sums();
            let next = &mut self.scratch.pressure_next;
            let walls = &self.walls;
            let sums = &mut self.scratch.interior_sums;
            self.interior =
                step::pressure::explicit_update(p, dt, predicted, walls, ff, &fw, next, sums);
        }
        std::mem::swap(&mut self.fluid.pressure, &mut self.scratch.pressure_next);
        let (predicted, pressure) = (&self.scratch.predicted, &self.fluid.pressure);
        let walls = &mut self.walls;
        let gradient = step::correct::GradientPairs {
            predicted,
            pressure,
        };
        self.nl.scatter_ff_beside(&gradient, |wf| {
            step::walls::pressure_from_fluid(pressure, wf.list(), walls);
        });
    }

    /// The converged pressure step (module `ppe`) in place of the explicit update: u*
    /// rebalanced in the predicted state, P^{n+1} and the wall pressures.
    fn converged_pressure(&mut self, dt: f64, body: BodyForce) -> Result<(), String> {
        let cv = self.converged.as_mut().expect("converged scheme");
        let sc = &mut self.scratch;
        let w = &mut self.walls;
        cv.pressure_step(
            &mut self.nl,
            ppe::Step {
                params: &self.params,
                dt,
                b: [body.x, body.z],
                predicted: &mut sc.predicted,
                balanced_u: &mut sc.u_next,
                balanced_w: &mut sc.w_next,
                walls: ppe::Walls {
                    x: &w.x,
                    z: &w.z,
                    u: &w.u,
                    w: &w.w,
                    sum: &w.weight_sum,
                    body: &w.body_sum,
                },
                p: &mut self.fluid.pressure,
                wp: &mut w.pressure,
            },
        )
    }

    /// The correction (over the sums of the pass over the pairs that the pressure step made,
    /// `step::correct::GradientPairs`) and the end of the step, in one parallel loop (in the
    /// variant with or without reflection and the buffer zone), with the vertical stretch of the
    /// volume hold.
    fn finish(
        &mut self,
        dt: f64,
        a: BaseAccel,
        stretch: Stretch,
        gather: step::handoff::Gather,
    ) -> Result<(), step::finish::Unfinished> {
        let finish = match (self.containment.reflection, self.buffer_zone) {
            (true, true) => step::finish::finish::<true, true>,
            (true, false) => step::finish::finish::<true, false>,
            (false, true) => step::finish::finish::<false, true>,
            (false, false) => step::finish::finish::<false, false>,
        };
        let screens = self.screens.as_ref().map(|s| s.force.iter().sum::<f64>());
        let FluidState {
            x,
            z,
            u,
            w,
            pressure,
            predicted_x,
            predicted_z,
        } = &mut self.fluid;
        let StepScratch {
            predicted,
            u_next,
            w_next,
            wall_force_x,
            wall_force_z,
            chunk_sums,
            ..
        } = &mut self.scratch;
        let sources = step::handoff::Sources {
            pressure,
            predicted: (predicted_x, predicted_z),
            candidates: self.nl.candidate_positions(),
        };
        let correction = step::correct::Correction {
            p: &self.params,
            dt,
            pressure,
            predicted,
            walls: &self.walls,
            ff: self.nl.ff_sums(),
            fw: &self.nl.fw,
        };
        let out = step::correct::Corrected {
            u_next,
            w_next,
            wall_force_x,
            wall_force_z,
        };
        finish(
            &self.containment,
            correction,
            a,
            stretch,
            screens,
            (x, z, u, w),
            out,
            &mut self.forces,
            &mut self.reflections,
            chunk_sums,
            (&mut self.handoff, gather, sources),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The probe elevation by brute force: the whole column summed at every 0.05 h grid point from one support
    /// above the column top down.
    fn elevation_fine_scan(s: &Solver, xp: f64) -> f64 {
        let k = &s.params.kernel;
        let reach = k.support();
        let col: Vec<(f64, f64)> = (0..s.fluid.len())
            .filter(|&i| (s.fluid.x[i] - xp).abs() < reach)
            .map(|i| (s.fluid.x[i] - xp, s.fluid.z[i]))
            .collect();
        let Some(ztop) = col.iter().map(|c| c.1).reduce(f64::max) else {
            return -s.params.still_depth;
        };
        let density = |zq: f64| {
            s.params.particle_mass
                * col
                    .iter()
                    .map(|&(dx, z)| k.w((dx * dx + (z - zq) * (z - zq)).sqrt()))
                    .sum::<f64>()
        };
        let (target, step) = (
            0.5 * s.params.rest_density,
            0.05 * s.params.smoothing_length,
        );
        let mut zq = ztop + reach;
        let mut prev = density(zq);
        while zq > -reach {
            let z = zq - step;
            let d = density(z);
            if d >= target {
                return z + (target - d) / (prev - d) * step - s.params.still_depth;
            }
            prev = d;
            zq = z;
        }
        -s.params.still_depth
    }

    /// Probes (docs/model.md#d14-wave-height-probes): the windowed probe sums find the same surface as summing the whole column at every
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

    /// Containment (docs/model.md#d15-containment): without reflection a particle thrown out of the tank is lost — parked, counted by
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
            .max_by(|&a, &b| {
                (s.fluid.x[a] + s.fluid.z[a]).total_cmp(&(s.fluid.x[b] + s.fluid.z[b]))
            })
            .unwrap();
        s.fluid.x[k] = sc.tank.length + 0.05;
        s.fluid.u[k] = 1.0;
        s.fluid.w[k] = -1.0;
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
        assert!(s.fluid.x[k] > sc.tank.length + s.containment.lost_margin);
        assert!(
            s.fluid.z[k].is_finite() && s.fluid.z[k] > -1.0,
            "parked, not falling: z = {}",
            s.fluid.z[k]
        );
        assert_eq!(s.fluid_inside(), (n - 1) as f64 / n as f64);
        // the tank carries the weight of the particles that stayed (fluid-momentum force)
        let weight = s.params.particle_mass * (n - 1) as f64 * s.params.gravity * s.params.breadth;
        assert!((fz + weight).abs() < 0.01 * weight, "Fz {fz} vs -{weight}");
    }
}
