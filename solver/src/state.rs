//! Snapshot of a solver's dynamic state: in-memory ([`SolverState`]) for get/set state and a
//! versioned little-endian byte format for serialisation (FMI fmi2SerializeFMUstate).
//!
//! The state is everything the next step reads: time, particle positions, velocities and
//! pressures, the intermediate positions at which the neighbour lists were built, the screens'
//! previous ghost velocities, the last forces and the reflection count, the position on the step
//! grid of `Solver::advance` with its pending partial step (module `clock`), plus the simulated
//! domain it belongs to. Restoring rebuilds the neighbour lists from the stored intermediate
//! positions, so a replay is bit-identical.
//!
//! A state is checked before anything of a solver changes ([`SolverState::check`], on parsing
//! and on restoring): sizes, finite values, non-negative pressures and every position inside
//! the domain, so that no restored state can make the neighbour search allocate without bound
//! or break its invariants.

use crate::clock::{Held, StepClock};
use crate::fluid::FluidState;
use crate::memory::{self, OutOfMemory};
use crate::scene::Domain;
use crate::tank::{BaseAccel, Force, TankForces};

/// Dynamic state of a [`crate::Solver`] ([`crate::Solver::state`], [`crate::Solver::set_state`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SolverState {
    /// Simulated time (s).
    pub(crate) time: f64,
    /// Internal steps taken.
    pub(crate) steps: u64,
    /// Particle reflections so far.
    pub(crate) reflections: u64,
    /// The tank forces of the last step.
    pub(crate) forces: TankForces,
    /// The simulated domain of the solver the state was taken from.
    pub(crate) domain: Domain,
    /// The fluid particles.
    pub(crate) fluid: FluidState,
    /// Positions at which the candidate neighbour lists were built, x (m).
    pub(crate) candidate_x: Vec<f64>,
    /// As [`SolverState::candidate_x`], z (m).
    pub(crate) candidate_z: Vec<f64>,
    /// Ghost velocities of the screens' last step (m/s; empty without screens).
    pub(crate) screen_velocity: Vec<f64>,
    /// Whether [`SolverState::screen_velocity`] holds a step's values.
    pub(crate) screen_velocity_known: bool,
    /// Position on the step grid and the pending partial step.
    pub(crate) clock: StepClock,
}

const MAGIC: &[u8; 8] = b"TLDSTAT4";

/// Bytes of the step-grid block that ends a serialized state ([`clock_bytes`]).
const CLOCK_BYTES: usize = 8 * 8;

/// Bytes before the arrays: magic, five u64 words, time, four forces, four domain bounds.
const HEADER: usize = 8 + 5 * 8 + 8 + 4 * 8 + 4 * 8;

/// Per-particle arrays of a state, in the order of the serialised format.
pub(crate) const PARTICLE_ARRAYS: usize = 9;

/// Names of the per-particle arrays in the serialised order, for messages.
const ARRAY_NAMES: [&str; PARTICLE_ARRAYS] = ["x", "z", "u", "w", "p", "x*", "z*", "x_c", "z_c"];

/// A solver's per-particle arrays in the serialised order ([`ARRAY_NAMES`]).
fn particle_arrays<'a>(
    f: &'a FluidState,
    candidate_x: &'a [f64],
    candidate_z: &'a [f64],
) -> [&'a [f64]; PARTICLE_ARRAYS] {
    in_serialised_order(
        (&f.x, &f.z, &f.u, &f.w),
        &f.pressure,
        (&f.predicted_x, &f.predicted_z),
        (candidate_x, candidate_z),
    )
}

/// Positions and velocities, pressure, predicted positions and candidate positions (all of the
/// same particles) in the serialised order ([`ARRAY_NAMES`]).
pub(crate) fn in_serialised_order<'a>(
    (x, z, u, w): (&'a [f64], &'a [f64], &'a [f64], &'a [f64]),
    pressure: &'a [f64],
    (predicted_x, predicted_z): (&'a [f64], &'a [f64]),
    (candidate_x, candidate_z): (&'a [f64], &'a [f64]),
) -> [&'a [f64]; PARTICLE_ARRAYS] {
    [
        x,
        z,
        u,
        w,
        pressure,
        predicted_x,
        predicted_z,
        candidate_x,
        candidate_z,
    ]
}

fn domain_array(d: &Domain) -> [f64; 4] {
    [d.x0, d.x1, d.z0, d.z1]
}

impl SolverState {
    /// A state of `n` fluid particles and `ns` screen ghosts, its arrays reserved fallibly
    /// (to be filled by the solver).
    pub(crate) fn with_capacity(n: usize, ns: usize, domain: Domain) -> Result<Self, OutOfMemory> {
        let what = "a solver state";
        let mut st = SolverState {
            time: 0.0,
            steps: 0,
            reflections: 0,
            forces: TankForces::default(),
            domain,
            fluid: FluidState::default(),
            candidate_x: Vec::new(),
            candidate_z: Vec::new(),
            screen_velocity: Vec::new(),
            screen_velocity_known: false,
            clock: StepClock::default(),
        };
        for a in st.particle_arrays_mut() {
            memory::reserve(a, n, what)?;
        }
        memory::reserve(&mut st.screen_velocity, ns, what)?;
        Ok(st)
    }

    /// The per-particle arrays in the serialised order ([`ARRAY_NAMES`]).
    pub(crate) fn particle_arrays(&self) -> [&[f64]; PARTICLE_ARRAYS] {
        particle_arrays(&self.fluid, &self.candidate_x, &self.candidate_z)
    }

    /// Copy a solver's particles into the state, reusing its buffers (no allocation once they
    /// hold the length): the fluid and the positions at which its candidate lists were built.
    ///
    /// On the calling thread: a parallel copy cost the doStep of two threads twice as much as
    /// this one (docs/performance.md#alternatives-measured-and-not-used).
    pub(crate) fn capture_particles(&mut self, fluid: &FluidState, (xc, zc): (&[f64], &[f64])) {
        let src = particle_arrays(fluid, xc, zc);
        for (d, s) in self.particle_arrays_mut().into_iter().zip(src) {
            d.clear();
            d.extend_from_slice(s);
        }
    }

    /// The per-particle arrays in the serialised order, to fill.
    pub(crate) fn particle_arrays_mut(&mut self) -> [&mut Vec<f64>; PARTICLE_ARRAYS] {
        let f = &mut self.fluid;
        [
            &mut f.x,
            &mut f.z,
            &mut f.u,
            &mut f.w,
            &mut f.pressure,
            &mut f.predicted_x,
            &mut f.predicted_z,
            &mut self.candidate_x,
            &mut self.candidate_z,
        ]
    }

    /// Simulated time of the state (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Number of fluid particles of the state.
    pub fn n_fluid(&self) -> usize {
        self.fluid.len()
    }

    /// Whether a solver of `n` fluid particles, `ns` screen ghosts, this `domain` and internal
    /// step `dt` (s) can take this state: its sizes and domain, [`SolverState::check`], a
    /// pending step shorter than dt and, if `nonnegative_pressure` (the explicit scheme, which
    /// clips its pressures at 0; the converged scheme's solution may be negative), pressures
    /// >= 0. The first problem found is the error.
    pub(crate) fn check_for(
        &self,
        n: usize,
        ns: usize,
        domain: &Domain,
        dt: f64,
        nonnegative_pressure: bool,
    ) -> Result<(), String> {
        if self.particle_arrays().iter().any(|a| a.len() != n) {
            return Err(format!(
                "state holds {} particles, this solver has {n}",
                self.fluid.len()
            ));
        }
        if self.screen_velocity.len() != ns {
            return Err(format!(
                "state holds {} screen ghosts, this solver has {ns}",
                self.screen_velocity.len()
            ));
        }
        let (theirs, own) = (domain_array(&self.domain), domain_array(domain));
        if theirs.map(f64::to_bits) != own.map(f64::to_bits) {
            return Err(format!(
                "the state's simulated domain {theirs:?} is not this solver's {own:?} (another tank)"
            ));
        }
        self.check()?;
        let pressure = &self.fluid.pressure;
        let negative = nonnegative_pressure
            .then(|| pressure.iter().position(|&p| p < 0.0))
            .flatten();
        if let Some(i) = negative {
            return Err(format!(
                "the pressure of particle {i} is {} Pa (the explicit scheme keeps it >= 0)",
                pressure[i]
            ));
        }
        if self.clock.into >= dt {
            return Err(format!(
                "state's pending step covers {} s, more than this solver's dt = {dt} s",
                self.clock.into
            ));
        }
        Ok(())
    }

    /// The checks of a state any solver could restore: the arrays have one length, the domain
    /// is finite and ordered, time, forces, velocities, pressures and screen velocities are
    /// finite, the positions x, the predicted positions x* and the list
    /// build positions x_c are inside the domain, and the step grid's pending step is finite and
    /// consistent. The first problem found is the error.
    pub fn check(&self) -> Result<(), String> {
        check_clock(&self.clock)?;
        let n = self.fluid.len();
        let arrays = self.particle_arrays();
        if arrays.iter().any(|a| a.len() != n) {
            return Err("the particle arrays of the state differ in length".into());
        }
        let domain = self.domain;
        if !domain.is_valid() {
            return Err(format!(
                "the state's domain {:?} is not a region",
                domain_array(&domain)
            ));
        }
        if !self.time.is_finite() {
            return Err(format!("the state's time {} is not finite", self.time));
        }
        if let Some(f) = self.force_values().iter().find(|f| !f.is_finite()) {
            return Err(format!("a force of the state is {f}"));
        }
        for (a, name) in arrays.iter().zip(ARRAY_NAMES) {
            if let Some(i) = a.iter().position(|v| !v.is_finite()) {
                return Err(format!("{name} of particle {i} is {}", a[i]));
            }
        }
        let f = &self.fluid;
        let positions = [
            ("position", &f.x, &f.z),
            ("intermediate position", &f.predicted_x, &f.predicted_z),
            ("list build position", &self.candidate_x, &self.candidate_z),
        ];
        for (what, xs, zs) in positions {
            if let Some(i) = (0..n).find(|&i| !domain.contains(xs[i], zs[i])) {
                return Err(format!(
                    "the {what} of particle {i}, (x, z) = ({}, {}) m, is outside the simulated \
                     domain ({domain})",
                    xs[i], zs[i]
                ));
            }
        }
        if let Some(v) = self.screen_velocity.iter().find(|v| !v.is_finite()) {
            return Err(format!("a screen ghost velocity of the state is {v}"));
        }
        Ok(())
    }

    /// The four force components in the serialised order: momentum fx, fz, walls fx, fz (N).
    fn force_values(&self) -> [f64; 4] {
        let (m, w) = (self.forces.momentum, self.forces.walls);
        [m.fx, m.fz, w.fx, w.fz]
    }

    /// Size of [`SolverState::write_to`]'s bytes.
    pub fn encoded_len(&self) -> usize {
        HEADER + 8 * (PARTICLE_ARRAYS * self.fluid.len() + self.screen_velocity.len()) + CLOCK_BYTES
    }

    /// Serialise into `out` (exactly [`SolverState::encoded_len`] bytes): magic `TLDSTAT4`, the
    /// u64 words n (particles), ns (screen ghosts), steps, reflections, have_prev (0/1), then
    /// f64 time, four forces, the domain (x0, x1, z0, z1), the nine arrays x, z, u, w, p, x*,
    /// z*, x_c, z_c of n values each, the ns screen ghost velocities and the step-grid block
    /// (origin f64, k u64, into f64, impulse 2 f64, held kind u64: 0 empty, 1 one value,
    /// 2 mixed, held value 2 f64); little-endian.
    pub fn write_to(&self, out: &mut [u8]) {
        assert_eq!(out.len(), self.encoded_len(), "solver state buffer size");
        out[..8].copy_from_slice(MAGIC);
        let words = [
            self.fluid.len() as u64,
            self.screen_velocity.len() as u64,
            self.steps,
            self.reflections,
            self.screen_velocity_known as u64,
        ];
        let (forces, domain) = (self.force_values(), domain_array(&self.domain));
        let values = std::iter::once(&self.time)
            .chain(&forces)
            .chain(&domain)
            .chain(self.particle_arrays().into_iter().flatten())
            .chain(&self.screen_velocity);
        let bytes = words
            .iter()
            .map(|w| w.to_le_bytes())
            .chain(values.map(|v| v.to_le_bytes()));
        let (body, clock) = out.split_at_mut(out.len() - CLOCK_BYTES);
        for (chunk, b) in body[8..].chunks_exact_mut(8).zip(bytes) {
            chunk.copy_from_slice(&b);
        }
        clock.copy_from_slice(&clock_bytes(&self.clock));
    }

    /// Serialise ([`SolverState::write_to`]) into a new vector.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = vec![0; self.encoded_len()];
        self.write_to(&mut out);
        out
    }

    /// Parse bytes written by [`SolverState::write_to`]: the magic, the size for the counts
    /// (no arithmetic overflows), have_prev 0 or 1, then [`SolverState::check`].
    pub fn from_bytes(bytes: &[u8]) -> Result<SolverState, String> {
        if bytes.len() < HEADER || &bytes[..8] != MAGIC {
            return Err("not a TLD solver state of this version (bad magic or too short)".into());
        }
        let word = |k: usize| u64::from_le_bytes(bytes[8 + 8 * k..16 + 8 * k].try_into().unwrap());
        let (n, ns) = (word(0), word(1));
        let expect = n
            .checked_mul(PARTICLE_ARRAYS as u64)
            .and_then(|v| v.checked_add(ns))
            .and_then(|v| v.checked_mul(8))
            .and_then(|v| v.checked_add((HEADER + CLOCK_BYTES) as u64));
        if expect != Some(bytes.len() as u64) {
            return Err(format!(
                "state size {} bytes does not fit its counts of {n} particles and {ns} screen ghosts",
                bytes.len()
            ));
        }
        let screen_velocity_known = match word(4) {
            0 => false,
            1 => true,
            v => return Err(format!("the state's screen flag is {v}, not 0 or 1")),
        };
        let (n, ns) = (n as usize, ns as usize);
        let value =
            |k: usize| f64::from_le_bytes(bytes[48 + 8 * k..56 + 8 * k].try_into().unwrap());
        let what = "a solver state";
        let array =
            |first: usize, len: usize| memory::collect((first..first + len).map(value), what);
        let first = 9;
        let force = |k: usize| Force {
            fx: value(k),
            fz: value(k + 1),
        };
        let mut st = SolverState {
            time: value(0),
            steps: word(2),
            reflections: word(3),
            forces: TankForces {
                momentum: force(1),
                walls: force(3),
            },
            domain: Domain {
                x0: value(5),
                x1: value(6),
                z0: value(7),
                z1: value(8),
            },
            fluid: FluidState::default(),
            candidate_x: Vec::new(),
            candidate_z: Vec::new(),
            screen_velocity: array(first + PARTICLE_ARRAYS * n, ns)?,
            screen_velocity_known,
            clock: clock_from_bytes(&bytes[bytes.len() - CLOCK_BYTES..])?,
        };
        for (k, a) in st.particle_arrays_mut().into_iter().enumerate() {
            *a = array(first + k * n, n)?;
        }
        st.check()?;
        Ok(st)
    }
}

/// The step grid and pending step, little-endian: origin (f64), k (u64), into (f64), impulse
/// (2 f64), held kind (u64: 0 empty, 1 one value, 2 mixed), held value (2 f64).
fn clock_bytes(c: &StepClock) -> [u8; CLOCK_BYTES] {
    let (kind, v) = match c.held {
        Held::Empty => (0u64, BaseAccel::default()),
        Held::One(v) => (1, v),
        Held::Mixed => (2, BaseAccel::default()),
    };
    let words = [
        c.origin.to_bits(),
        c.k,
        c.into.to_bits(),
        c.impulse[0].to_bits(),
        c.impulse[1].to_bits(),
        kind,
        v.ax.to_bits(),
        v.az.to_bits(),
    ];
    let mut out = [0u8; CLOCK_BYTES];
    for (o, w) in out.chunks_exact_mut(8).zip(words) {
        o.copy_from_slice(&w.to_le_bytes());
    }
    out
}

/// Parse [`clock_bytes`] (an unknown held kind is an error; the values are checked by
/// [`check_clock`]).
fn clock_from_bytes(b: &[u8]) -> Result<StepClock, String> {
    let w = |k: usize| u64::from_le_bytes(b[8 * k..8 * k + 8].try_into().unwrap());
    let f = |k: usize| f64::from_bits(w(k));
    let v = BaseAccel { ax: f(6), az: f(7) };
    let held = match w(5) {
        0 => Held::Empty,
        1 => Held::One(v),
        2 => Held::Mixed,
        k => return Err(format!("state step grid: unknown held-input kind {k}")),
    };
    Ok(StepClock {
        origin: f(0),
        k: w(1),
        into: f(2),
        impulse: [f(3), f(4)],
        held,
    })
}

/// Refuse step-grid values no solver writes: non-finite, a negative pending step, or a pending
/// step without held inputs (or the reverse).
fn check_clock(c: &StepClock) -> Result<(), String> {
    let v = match c.held {
        Held::One(v) => v,
        _ => BaseAccel::default(),
    };
    let finite = [c.origin, c.into, c.impulse[0], c.impulse[1], v.ax, v.az]
        .iter()
        .all(|x| x.is_finite());
    if !finite || c.into < 0.0 || (c.held == Held::Empty) != (c.into == 0.0) {
        return Err("state step grid: non-finite or inconsistent pending step".into());
    }
    Ok(())
}
