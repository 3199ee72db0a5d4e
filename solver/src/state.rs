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
use crate::memory::{self, OutOfMemory};
use crate::scene::Domain;
use crate::solver::{BaseAccel, Force, Solver};
use rayon::prelude::*;

/// Dynamic state of a [`Solver`].
#[derive(Clone, Debug, PartialEq)]
pub struct SolverState {
    time: f64,
    steps: u64,
    reflections: u64,
    have_prev: bool,
    forces: [f64; 4],
    domain: [f64; 4],
    arrays: [Vec<f64>; 9],
    screen_prev: Vec<f64>,
    clock: StepClock,
}

const MAGIC: &[u8; 8] = b"TLDSTAT4";

/// Bytes of the step-grid block that ends a serialized state ([`clock_bytes`]).
const CLOCK_BYTES: usize = 8 * 8;

/// Bytes before the arrays: magic, five u64 words, time, four forces, four domain bounds.
const HEADER: usize = 8 + 5 * 8 + 8 + 4 * 8 + 4 * 8;

/// Names of the nine per-particle arrays, for messages.
const ARRAYS: [&str; 9] = ["x", "z", "u", "w", "p", "x*", "z*", "x_c", "z_c"];

fn domain_array(d: &Domain) -> [f64; 4] {
    [d.x0, d.x1, d.z0, d.z1]
}

impl Solver {
    /// Capture the dynamic state (infallible form of [`Solver::try_state`]; panics if the
    /// memory is refused).
    pub fn state(&self) -> SolverState {
        self.try_state()
            .unwrap_or_else(|e| panic!("solver state: {e}"))
    }

    /// Capture the dynamic state, its arrays allocated fallibly.
    pub fn try_state(&self) -> Result<SolverState, OutOfMemory> {
        let n = self.x.len();
        let what = "a solver state";
        let mut st = SolverState {
            time: 0.0,
            steps: 0,
            reflections: 0,
            have_prev: false,
            forces: [0.0; 4],
            domain: [0.0; 4],
            arrays: Default::default(),
            screen_prev: Vec::new(),
            clock: StepClock::default(),
        };
        for a in &mut st.arrays {
            memory::reserve(a, n, what)?;
        }
        let ns = self.screens.as_ref().map_or(0, |s| s.u_prev.len());
        memory::reserve(&mut st.screen_prev, ns, what)?;
        self.state_into(&mut st);
        Ok(st)
    }

    /// Capture the dynamic state into `st`, reusing its buffers (no allocation once sized).
    pub(crate) fn state_into(&self, st: &mut SolverState) {
        st.time = self.time;
        st.steps = self.steps;
        st.reflections = self.reflections;
        st.clock = self.clock;
        st.have_prev = self.screens.as_ref().is_some_and(|s| s.have_prev);
        st.forces = [
            self.force_momentum.fx,
            self.force_momentum.fz,
            self.force_walls.fx,
            self.force_walls.fz,
        ];
        st.domain = domain_array(&self.cfg.domain);
        let (xc, zc) = self.nl_candidate_positions();
        let srcs: [&[f64]; 9] = [
            &self.x, &self.z, &self.u, &self.w, &self.p, &self.xs, &self.zs, xc, zc,
        ];
        // copied by thread blocks, all arrays in one parallel loop (no allocation): each thread
        // copies the particles it works on (`crate::blocks`); every array has the fluid's length
        let len = crate::blocks::min_len(self.x.len());
        for (dst, src) in st.arrays.iter_mut().zip(srcs) {
            dst.resize(src.len(), 0.0);
        }
        let [d0, d1, d2, d3, d4, d5, d6, d7, d8] = &mut st.arrays;
        (
            d0.par_chunks_mut(len),
            d1.par_chunks_mut(len),
            d2.par_chunks_mut(len),
            d3.par_chunks_mut(len),
            d4.par_chunks_mut(len),
            d5.par_chunks_mut(len),
            d6.par_chunks_mut(len),
            d7.par_chunks_mut(len),
            d8.par_chunks_mut(len),
        )
            .into_par_iter()
            .enumerate()
            .for_each(|(b, (c0, c1, c2, c3, c4, c5, c6, c7, c8))| {
                let i0 = b * len;
                for (c, s) in [c0, c1, c2, c3, c4, c5, c6, c7, c8].into_iter().zip(srcs) {
                    c.copy_from_slice(&s[i0..i0 + c.len()]);
                }
            });
        match &self.screens {
            Some(s) => st.screen_prev.clone_from(&s.u_prev),
            None => st.screen_prev.clear(),
        }
    }

    /// Restore a state captured from a solver of the same scene. The state is checked first
    /// (sizes, this solver's domain, [`SolverState::check`]): a refused state changes nothing.
    pub fn set_state(&mut self, st: &SolverState) -> Result<(), String> {
        let n = self.x.len();
        if st.arrays.iter().any(|a| a.len() != n) {
            return Err(format!(
                "state holds {} particles, this solver has {n}",
                st.arrays[0].len()
            ));
        }
        let ns = self.screens.as_ref().map_or(0, |s| s.u_prev.len());
        if st.screen_prev.len() != ns {
            return Err(format!(
                "state holds {} screen ghosts, this solver has {ns}",
                st.screen_prev.len()
            ));
        }
        let own = domain_array(&self.cfg.domain);
        if st.domain.map(f64::to_bits) != own.map(f64::to_bits) {
            return Err(format!(
                "the state's simulated domain {:?} is not this solver's {own:?} (another tank)",
                st.domain
            ));
        }
        st.check()?;
        if st.clock.into >= self.cfg.dt_max {
            return Err(format!(
                "state's pending step covers {} s, more than this solver's dt = {} s",
                st.clock.into, self.cfg.dt_max
            ));
        }
        self.time = st.time;
        self.clock = st.clock;
        self.steps = st.steps;
        self.reflections = st.reflections;
        self.force_momentum = Force {
            fx: st.forces[0],
            fz: st.forces[1],
        };
        self.force_walls = Force {
            fx: st.forces[2],
            fz: st.forces[3],
        };
        let [x, z, u, w, p, xs, zs, xc, zc] = &st.arrays;
        self.x.copy_from_slice(x);
        self.z.copy_from_slice(z);
        self.u.copy_from_slice(u);
        self.w.copy_from_slice(w);
        self.p.copy_from_slice(p);
        self.xs.copy_from_slice(xs);
        self.zs.copy_from_slice(zs);
        if let Some(s) = self.screens.as_mut() {
            s.u_prev.copy_from_slice(&st.screen_prev);
            s.have_prev = st.have_prev;
        }
        self.rebuild_neighbours(xc, zc).map_err(|e| e.to_string())
    }
}

impl SolverState {
    /// Simulated time of the state (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Number of fluid particles of the state.
    pub fn n_fluid(&self) -> usize {
        self.arrays[0].len()
    }

    /// The checks of a state any solver could restore: the arrays have one length, the domain
    /// is finite and ordered, time, forces, velocities, pressures and screen velocities are
    /// finite, pressures are >= 0, the positions x, the intermediate positions x* and the list
    /// build positions x_c are inside the domain, and the step grid's pending step is finite and
    /// consistent. The first problem found is the error.
    pub fn check(&self) -> Result<(), String> {
        check_clock(&self.clock)?;
        let n = self.arrays[0].len();
        if self.arrays.iter().any(|a| a.len() != n) {
            return Err("the particle arrays of the state differ in length".into());
        }
        let [x0, x1, z0, z1] = self.domain;
        let domain = Domain { x0, x1, z0, z1 };
        if !domain.is_valid() {
            return Err(format!(
                "the state's domain {:?} is not a region",
                self.domain
            ));
        }
        if !self.time.is_finite() {
            return Err(format!("the state's time {} is not finite", self.time));
        }
        if let Some(f) = self.forces.iter().find(|f| !f.is_finite()) {
            return Err(format!("a force of the state is {f}"));
        }
        for (a, name) in self.arrays.iter().zip(ARRAYS) {
            if let Some(i) = a.iter().position(|v| !v.is_finite()) {
                return Err(format!("{name} of particle {i} is {}", a[i]));
            }
        }
        if let Some(i) = self.arrays[4].iter().position(|&p| p < 0.0) {
            return Err(format!(
                "the pressure of particle {i} is {} Pa (the scheme keeps it >= 0)",
                self.arrays[4][i]
            ));
        }
        for (k, (a, b)) in [(0, 1), (5, 6), (7, 8)].into_iter().enumerate() {
            let (xs, zs) = (&self.arrays[a], &self.arrays[b]);
            if let Some(i) = (0..n).find(|&i| !domain.contains(xs[i], zs[i])) {
                let what = ["position", "intermediate position", "list build position"][k];
                return Err(format!(
                    "the {what} of particle {i}, (x, z) = ({}, {}) m, is outside the simulated \
                     domain ({domain})",
                    xs[i], zs[i]
                ));
            }
        }
        if let Some(v) = self.screen_prev.iter().find(|v| !v.is_finite()) {
            return Err(format!("a screen ghost velocity of the state is {v}"));
        }
        Ok(())
    }

    /// Size of [`SolverState::write_to`]'s bytes.
    pub fn encoded_len(&self) -> usize {
        HEADER + 8 * (9 * self.arrays[0].len() + self.screen_prev.len()) + CLOCK_BYTES
    }

    /// Serialise into `out` (exactly [`SolverState::encoded_len`] bytes): magic `TLDSTAT4`, the
    /// u64 words n (particles), ns (screen ghosts), steps, reflections, have_prev (0/1), then
    /// f64 time, four forces, the domain (x0, x1, z0, z1), the nine arrays x, z, u, w, p, x*,
    /// z*, x_c, z_c of n values each, the ns screen ghost velocities and the step-grid block
    /// ([`clock_bytes`]); little-endian.
    pub fn write_to(&self, out: &mut [u8]) {
        assert_eq!(out.len(), self.encoded_len(), "solver state buffer size");
        let n = self.arrays[0].len();
        out[..8].copy_from_slice(MAGIC);
        let words = [
            n as u64,
            self.screen_prev.len() as u64,
            self.steps,
            self.reflections,
            self.have_prev as u64,
        ];
        let values = std::iter::once(&self.time)
            .chain(&self.forces)
            .chain(&self.domain)
            .chain(self.arrays.iter().flatten())
            .chain(&self.screen_prev);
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
            .checked_mul(9)
            .and_then(|v| v.checked_add(ns))
            .and_then(|v| v.checked_mul(8))
            .and_then(|v| v.checked_add((HEADER + CLOCK_BYTES) as u64));
        if expect != Some(bytes.len() as u64) {
            return Err(format!(
                "state size {} bytes does not fit its counts of {n} particles and {ns} screen ghosts",
                bytes.len()
            ));
        }
        let have_prev = match word(4) {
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
        let mut arrays: [Vec<f64>; 9] = Default::default();
        for (k, a) in arrays.iter_mut().enumerate() {
            *a = array(first + k * n, n)?;
        }
        let st = SolverState {
            time: value(0),
            steps: word(2),
            reflections: word(3),
            have_prev,
            forces: [value(1), value(2), value(3), value(4)],
            domain: [value(5), value(6), value(7), value(8)],
            arrays,
            screen_prev: array(first + 9 * n, ns)?,
            clock: clock_from_bytes(&bytes[bytes.len() - CLOCK_BYTES..])?,
        };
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
