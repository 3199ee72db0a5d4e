//! What the last internal step of a call of `Solver::advance` hands on to the next call,
//! gathered in its finishing pass ([`super::finish`]) while each thread still holds its own block
//! of particles in its cache: the particle arrays of the next call's snapshot (the state a call
//! is redone from when a step breaks the time-step limit).
//!
//! Gathered there, the snapshot needs no copy of its own on the calling thread alone: at two
//! threads such a copy reads the other thread's half of the arrays out of that thread's cache,
//! and a parallel copy of its own would add a fork-join to the step. The values are the same
//! bits as a copy after the call.
//!
//! What was gathered stays current until the state changes: every step and every restore
//! forgets it ([`Handoff::forget`]). On one thread the solver asks for no snapshot here: the
//! copy at the next call's start measured cheaper there (docs/performance.md).

use super::super::blocks::CHUNK;
use crate::state::{in_serialised_order, SolverState, PARTICLE_ARRAYS};
use rayon::iter::{repeat_n, Either};
use rayon::prelude::*;

/// What a step's finishing pass gathers for what follows it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Gather {
    /// The particle arrays of the next call's snapshot.
    pub snapshot: bool,
}

impl Gather {
    /// Nothing (every step but the last of a call, and every step of the converged scheme,
    /// whose particle shifting moves the particles after the finishing pass).
    pub const NOTHING: Gather = Gather { snapshot: false };
}

/// The particle arrays a snapshot holds besides the positions and velocities the finishing
/// pass writes; read-only in the pass.
#[derive(Clone, Copy)]
pub(crate) struct Sources<'a> {
    /// Pressure (Pa).
    pub pressure: &'a [f64],
    /// Predicted positions x*, z* of the step (m).
    pub predicted: (&'a [f64], &'a [f64]),
    /// Positions at which the neighbour candidates were built (m).
    pub candidates: (&'a [f64], &'a [f64]),
}

/// One chunk's share of what the pass gathers.
pub(crate) struct ChunkHandoff<'a> {
    /// The chunk's part of the snapshot's particle arrays, in the serialised order.
    snapshot: Option<[&'a mut [f64]; PARTICLE_ARRAYS]>,
}

impl ChunkHandoff<'_> {
    /// Gather from the chunk of particles `i0..i0 + x.len()` at the end of the step: x, z, u, w
    /// are the chunk's final positions and velocities.
    pub fn gather(self, i0: usize, (x, z, u, w): (&[f64], &[f64], &[f64], &[f64]), from: &Sources) {
        let r = i0..i0 + x.len();
        if let Some(dst) = self.snapshot {
            let ((px, pz), (xc, zc)) = (from.predicted, from.candidates);
            let src = in_serialised_order(
                (x, z, u, w),
                &from.pressure[r.clone()],
                (&px[r.clone()], &pz[r.clone()]),
                (&xc[r.clone()], &zc[r]),
            );
            for (d, s) in dst.into_iter().zip(src) {
                d.copy_from_slice(s);
            }
        }
    }
}

/// What the last step of a call gathered, kept by the solver with its buffers.
#[derive(Debug, Default)]
pub(crate) struct Handoff {
    /// The next call's snapshot (its particle arrays; the rest is filled at the call).
    next: Option<SolverState>,
    /// What the pass under way was asked for and could gather.
    asked: Gather,
    /// What was gathered and is current.
    ready: Gather,
}

impl Handoff {
    /// A handoff that can gather a snapshot into `next` (a state of the solver, for its sizes).
    pub fn new(next: SolverState) -> Handoff {
        Handoff {
            next: Some(next),
            ..Handoff::default()
        }
    }

    /// The state changed: nothing gathered is current.
    pub fn forget(&mut self) {
        self.ready = Gather::NOTHING;
    }

    /// The step whose pass gathered completed: what it gathered is current.
    pub fn completed(&mut self) {
        self.ready = self.asked;
    }

    /// Swap a gathered snapshot of the current state into `snapshot` (its particle arrays
    /// only); false, leaving `snapshot` as it was, when none is current.
    pub fn take_snapshot(&mut self, snapshot: &mut SolverState) -> bool {
        match (self.ready.snapshot, self.next.as_mut()) {
            (true, Some(next)) => {
                std::mem::swap(next, snapshot);
                self.ready.snapshot = false;
                true
            }
            _ => false,
        }
    }

    /// One target per chunk of `n` particles (chunks of [`CHUNK`], in order) for the
    /// finishing pass to gather what `gather` asks for; forgets what was gathered before.
    pub fn targets(
        &mut self,
        gather: Gather,
        n: usize,
    ) -> impl IndexedParallelIterator<Item = ChunkHandoff<'_>> {
        let nchunks = n.div_ceil(CHUNK);
        self.ready = Gather::NOTHING;
        self.asked = Gather {
            snapshot: gather.snapshot && self.next.is_some(),
        };
        match (gather.snapshot, self.next.as_mut()) {
            (true, Some(next)) => {
                for v in next.particle_arrays_mut() {
                    v.resize(n, 0.0);
                }
                let [a, b, c, d, e, f, g, h, i] = next.particle_arrays_mut();
                Either::Left(
                    (
                        a.par_chunks_mut(CHUNK),
                        b.par_chunks_mut(CHUNK),
                        c.par_chunks_mut(CHUNK),
                        d.par_chunks_mut(CHUNK),
                        e.par_chunks_mut(CHUNK),
                        f.par_chunks_mut(CHUNK),
                        g.par_chunks_mut(CHUNK),
                        h.par_chunks_mut(CHUNK),
                        i.par_chunks_mut(CHUNK),
                    )
                        .into_par_iter()
                        .map(|(a, b, c, d, e, f, g, h, i)| Some([a, b, c, d, e, f, g, h, i])),
                )
            }
            _ => Either::Right(repeat_n((), nchunks).map(|()| None)),
        }
        .map(|snapshot| ChunkHandoff { snapshot })
    }
}
