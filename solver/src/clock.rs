//! The SPH's own step grid: how a communication step of any length advances the solver.
//!
//! The liquid advances on the fixed grid `t_k = origin + k dt` (times computed as `k dt`, no
//! accumulated drift), whatever durations the caller asks for. A call of [`Solver::advance`]
//! covering `[t_c, t_c + h]` completes every internal step whose end `t_{k+1}` is at most
//! `t_c + h` (within [`GRID_TOLERANCE`] dt); a remainder shorter than dt stays *pending* until
//! later calls cover the rest of its step. No call ever takes an SPH step shorter than dt (the
//! explicit pressure equation scales with 1/dt and 1/dt²: a 1e-15 s step would give pressures
//! of 1e8 Pa), so a step size that is tiny, not a multiple of dt or irregular advances the same
//! liquid as regular steps.
//!
//! Inputs are the caller's zero-order holds: each internal step is driven by the time average
//! of the held accelerations over that step (their integral over the covered pieces divided by
//! dt). When one value covered the whole step it is used exactly, so a caller stepping on
//! multiples of dt gets the same bits as stepping internal step by internal step.
//!
//! [`Solver::advance`]: crate::Solver::advance

use crate::tank::BaseAccel;

/// A communication point within this fraction of dt of a grid time counts as that grid time
/// (absorbs the rounding of `t + h` sums: a caller stepping on multiples of dt completes
/// exactly its steps) and leaves nothing pending.
pub const GRID_TOLERANCE: f64 = 1e-9;

/// What the covered part of the pending internal step was driven with.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) enum Held {
    /// Nothing covered yet.
    #[default]
    Empty,
    /// Every covered piece held this value.
    One(BaseAccel),
    /// Pieces with different values (the step takes the time average).
    Mixed,
}

/// Position on the step grid and the pending partial step (part of the solver state).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct StepClock {
    /// Time of grid step 0 (s): 0 for a new solver, the solver time after a raw
    /// [`crate::Solver::step`].
    pub origin: f64,
    /// Internal steps completed on the grid since the origin.
    pub k: u64,
    /// Time covered of the pending internal step (s), `0 <= into < dt`.
    pub into: f64,
    /// Integral of (ax, az) over the covered part of the pending step (m/s).
    pub impulse: [f64; 2],
    /// The value(s) held over the covered part.
    pub held: Held,
}

/// The internal steps one call completes and the clock after them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Plan {
    /// Internal steps of dt to take.
    pub steps: u64,
    /// Acceleration of the first of them (the pending step's time average); the others hold
    /// the call's input exactly.
    pub first: BaseAccel,
    /// The clock once the steps are taken.
    pub next: StepClock,
}

impl StepClock {
    /// A grid starting at `origin` with nothing pending.
    pub fn at(origin: f64) -> StepClock {
        StepClock {
            origin,
            ..StepClock::default()
        }
    }

    /// Time of grid step `k` (s).
    pub fn grid_time(&self, k: u64, dt: f64) -> f64 {
        self.origin + k as f64 * dt
    }

    /// Number of internal steps a call covering `duration` seconds completes.
    pub fn steps_for(&self, duration: f64, dt: f64) -> u64 {
        let total = self.into + duration;
        let reach = total + GRID_TOLERANCE * dt;
        // the float estimate, then exact: the largest n with n dt <= reach
        let mut n = (reach / dt).floor().max(0.0) as u64;
        while n > 0 && n as f64 * dt > reach {
            n -= 1;
        }
        while n < u64::MAX && (n + 1) as f64 * dt <= reach {
            n += 1;
        }
        n
    }

    /// Split a call covering `duration` seconds (> 0) with `a` held into the internal steps it
    /// completes, their inputs and the clock after them.
    pub fn plan(&self, duration: f64, a: BaseAccel, dt: f64) -> Plan {
        let steps = self.steps_for(duration, dt);
        if steps == 0 {
            let held = match self.held {
                Held::Empty => Held::One(a),
                Held::One(v) if v == a => Held::One(a),
                _ => Held::Mixed,
            };
            return Plan {
                steps,
                first: a,
                next: StepClock {
                    into: self.into + duration,
                    impulse: [
                        self.impulse[0] + a.ax * duration,
                        self.impulse[1] + a.az * duration,
                    ],
                    held,
                    ..*self
                },
            };
        }
        // the call covers the rest of the pending step (up to its grid end), then whole steps
        let first = match self.held {
            Held::Empty => a,
            Held::One(v) if v == a => a,
            _ => {
                let w = dt - self.into;
                BaseAccel {
                    ax: (self.impulse[0] + a.ax * w) / dt,
                    az: (self.impulse[1] + a.az * w) / dt,
                }
            }
        };
        // what is left past the last completed grid time (within the tolerance: nothing)
        let rest = self.into + duration - steps as f64 * dt;
        let next = if rest > GRID_TOLERANCE * dt {
            StepClock {
                origin: self.origin,
                k: self.k + steps,
                into: rest,
                impulse: [a.ax * rest, a.az * rest],
                held: Held::One(a),
            }
        } else {
            StepClock {
                k: self.k + steps,
                ..StepClock::at(self.origin)
            }
        };
        Plan { steps, first, next }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: BaseAccel = BaseAccel { ax: 0.3, az: -0.1 };
    const B: BaseAccel = BaseAccel { ax: -0.5, az: 0.2 };

    #[test]
    fn whole_multiples_complete_exactly_their_steps() {
        let c = StepClock::default();
        for (h, dt, n) in [
            (0.01, 5e-4, 20),
            (0.01, 1e-3, 10),
            (1e-3, 1e-3, 1),
            (0.003, 1e-3, 3),
        ] {
            let p = c.plan(h, A, dt);
            assert_eq!((p.steps, p.first), (n, A), "h = {h}, dt = {dt}");
            assert_eq!(p.next, StepClock { k: n, ..c });
        }
        // the pending part is measured from the grid: no t + h sums, no drift
        let p = c.plan(0.1, A, 0.1);
        let q = p.next.plan(0.2, A, 0.1);
        assert_eq!((q.steps, q.next.into, q.next.k), (2, 0.0, 3));
    }

    #[test]
    fn short_steps_accumulate_and_average() {
        let dt = 1e-3;
        let c = StepClock::default();
        let p = c.plan(0.4e-3, A, dt);
        assert_eq!(p.steps, 0);
        let q = p.next.plan(0.4e-3, A, dt);
        assert_eq!((q.steps, q.next.held), (0, Held::One(A)));
        // the same value over the whole step: used exactly
        let r = q.next.plan(0.2e-3, A, dt);
        assert_eq!((r.steps, r.first), (1, A));
        assert_eq!(r.next.into, 0.0);
        // two values: the time average over the step, the remainder pending with the last one
        let r = q.next.plan(0.5e-3, B, dt);
        assert_eq!(r.steps, 1);
        assert!((r.first.ax - (0.8 * A.ax + 0.2 * B.ax)).abs() < 1e-15);
        assert!((r.first.az - (0.8 * A.az + 0.2 * B.az)).abs() < 1e-15);
        assert!((r.next.into - 0.3e-3).abs() < 1e-15);
        assert_eq!(r.next.held, Held::One(B));
    }

    #[test]
    fn a_tiny_step_takes_no_internal_step() {
        for h in [1e-9, 1e-15, 1e-300] {
            let p = StepClock::default().plan(h, A, 5e-4);
            assert_eq!(p.steps, 0);
            assert_eq!(p.next.into, h);
        }
        // a long call after a tiny one: the first step averages, the others hold B
        let p = StepClock::default().plan(1e-300, A, 5e-4);
        let q = p.next.plan(0.01, B, 5e-4);
        assert_eq!(q.steps, 20);
        // A's weight 1e-300 vanishes in the average
        assert!((q.first.ax - B.ax).abs() < 1e-16 && (q.first.az - B.az).abs() < 1e-16);
        assert_eq!(
            q.next,
            StepClock {
                k: 20,
                ..StepClock::default()
            }
        );
        // a remainder of a rounding error is no pending step
        let r = StepClock::default().plan(0.01 + 1e-18, A, 5e-4);
        assert_eq!((r.steps, r.next.into, r.next.held), (20, 0.0, Held::Empty));
    }
}
