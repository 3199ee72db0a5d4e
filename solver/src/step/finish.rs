//! End of the step: positions `x^{n+1} = x^n + dt (u^n + u^{n+1})/2`
//! (docs/model.md#d10-correction-and-position-update), containment
//! (docs/model.md#d15-containment), the tank force from the change of the fluid's momentum
//! (docs/model.md#d13-tank-force) and the time-step limit (docs/model.md#time-step).
//!
//! Runs over fixed chunks of [`CHUNK`] particles in parallel (each thread on its own block, so
//! the arrays stay in the cache of the thread that uses them next); the chunk sums (momentum
//! change, wall forces, counts, fastest particle) are combined in chunk order, so the result
//! does not depend on the thread count.

use super::correct::{Corrected, Correction};
use super::handoff::{self, Handoff};
use crate::blocks::{self, CHUNK};
use crate::containment::Containment;
use crate::scene::Domain;
use crate::tank::{BaseAccel, Force, TankForces};
use rayon::prelude::*;

/// The vertical stretch of the volume hold (docs/model.md#volume-hold-of-the-explicit-scheme):
/// a new height z becomes z + rate (z − anchor).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Stretch {
    /// Relative stretch of the step (dimensionless; 0 leaves the heights unchanged).
    pub rate: f64,
    /// Height it is taken from (m): the lowest interior particle.
    pub anchor: f64,
}

impl Stretch {
    /// No stretch (the converged scheme, or no reference).
    pub const NONE: Stretch = Stretch {
        rate: 0.0,
        anchor: 0.0,
    };
}

/// Why a step could not be finished.
pub(crate) struct Unfinished {
    /// True when the step broke the time-step limit (a smaller step may succeed).
    pub time_step_limit: bool,
    /// What happened, where and why.
    pub message: String,
}

/// The velocity correction ([`Correction`], into the scratch's corrected velocities and wall
/// pair forces), then the fluid moved to t^{n+1} in place, the tank `forces` and the count of
/// `reflections` (updated also when the step then breaks the time-step limit), chunk by chunk
/// in one parallel loop; `screen_force_x` is the screens' horizontal force on the tank (N/m,
/// None without screens); the new heights are stretched by `stretch`, the volume hold
/// (docs/model.md#volume-hold-of-the-explicit-scheme). Each chunk, once finished, gathers what
/// `gather` asks for into `handoff` (module [`handoff`]). `REFLECTION`: with the containment's
/// reflection; `BUFFER_ZONE`: the correction's buffer zone ([`Correction::run`]).
#[allow(clippy::too_many_arguments)]
pub(crate) fn finish<const REFLECTION: bool, const BUFFER_ZONE: bool>(
    containment: &Containment,
    correction: Correction<'_>,
    a: BaseAccel,
    stretch: Stretch,
    screen_force_x: Option<f64>,
    (x, z, u, w): (&mut [f64], &mut [f64], &mut [f64], &mut [f64]),
    scratch: Corrected<'_>,
    forces: &mut TankForces,
    reflections: &mut u64,
    parts: &mut Vec<ChunkSums>,
    (handoff, gather, sources): (&mut Handoff, handoff::Gather, handoff::Sources),
) -> Result<(), Unfinished> {
    let (p, dt) = (correction.p, correction.dt);
    let n = x.len();
    let nchunks = n.div_ceil(CHUNK);
    let Corrected {
        u_next,
        w_next,
        wall_force_x,
        wall_force_z,
    } = scratch;
    x.par_chunks_mut(CHUNK)
        .zip(z.par_chunks_mut(CHUNK))
        .zip(u.par_chunks_mut(CHUNK).zip(w.par_chunks_mut(CHUNK)))
        .zip(
            (u_next.par_chunks_mut(CHUNK))
                .zip(w_next.par_chunks_mut(CHUNK))
                .zip(
                    wall_force_x
                        .par_chunks_mut(CHUNK)
                        .zip(wall_force_z.par_chunks_mut(CHUNK)),
                ),
        )
        .zip(handoff.targets(gather, n))
        .enumerate()
        .with_min_len(blocks::min_len(nchunks))
        .map(|(k, ((((x, z), (u, w)), ((un, wn), (fx, fz))), to))| {
            let i0 = k * CHUNK;
            let out = Corrected {
                u_next: &mut *un,
                w_next: &mut *wn,
                wall_force_x: &mut *fx,
                wall_force_z: &mut *fz,
            };
            correction.run::<BUFFER_ZONE>(i0..i0 + x.len(), out);
            let part = Chunk {
                i0,
                x: &mut *x,
                z: &mut *z,
                u: &mut *u,
                w: &mut *w,
                u_next: un,
                w_next: wn,
                wall_force_x: fx,
                wall_force_z: fz,
            }
            .finish::<REFLECTION>(containment, &p.domain, dt, stretch);
            if part.error.is_none() {
                to.gather(i0, (x, z, u, w), &sources);
            }
            part
        })
        .collect_into_vec(parts);
    let mut tot = ChunkSums::default();
    for part in parts.iter() {
        if let Some(e) = &part.error {
            return Err(Unfinished {
                time_step_limit: false,
                message: e.clone(),
            });
        }
        tot.momentum_x += part.momentum_x;
        tot.momentum_z += part.momentum_z;
        tot.wall_force_x += part.wall_force_x;
        tot.wall_force_z += part.wall_force_z;
        tot.lost += part.lost;
        tot.reflections += part.reflections;
        if part.max_speed2 > tot.max_speed2 {
            tot.max_speed2 = part.max_speed2;
            tot.fastest = part.fastest;
        }
    }
    *reflections = reflections.saturating_add(tot.reflections);
    let m = p.particle_mass;
    let mass = m * (n - tot.lost) as f64;
    let b = p.breadth;
    let mut wall_fx = tot.wall_force_x;
    if let Some(f) = screen_force_x {
        wall_fx += f;
    }
    *forces = TankForces {
        momentum: Force {
            fx: -b * (m * tot.momentum_x / dt + mass * a.ax),
            fz: -b * (m * tot.momentum_z / dt + mass * (a.az + p.gravity)),
        },
        walls: Force {
            fx: b * wall_fx,
            fz: b * tot.wall_force_z,
        },
    };
    let (umax, worst) = (tot.max_speed2.sqrt(), tot.fastest);
    let (cfl, h) = (p.cfl, p.smoothing_length);
    if umax > 0.0 && dt > cfl * h / umax {
        return Err(Unfinished {
            time_step_limit: true,
            message: format!(
                "time-step limit violated: dt = {dt:.3e} s > cfl * (smoothing length) / u_max = {} * {:.4} m / {umax:.3} m/s = {:.3e} s; fluid particle {worst} at (x, z) = ({:.4}, {:.4}) m moves at {umax:.3} m/s. Reduce dt or the excitation.",
                cfl,
                h,
                cfl * h / umax,
                x[worst],
                z[worst]
            ),
        });
    }
    Ok(())
}

/// Sums of one chunk.
#[derive(Clone, Debug, Default)]
pub(crate) struct ChunkSums {
    /// Change of the horizontal velocity (m/s), summed over the particles.
    momentum_x: f64,
    /// Change of the vertical velocity (m/s), summed.
    momentum_z: f64,
    /// Wall pair forces per unit breadth (N/m), summed.
    wall_force_x: f64,
    /// As `wall_force_x`, vertical.
    wall_force_z: f64,
    /// Largest squared speed (m2/s2).
    max_speed2: f64,
    /// Its particle (the first one in index order).
    fastest: usize,
    /// Lost particles.
    lost: usize,
    /// Reflected particles.
    reflections: u64,
    /// The first non-finite particle of the chunk, as a message.
    error: Option<String>,
}

/// One chunk: the particles `i0..i0 + x.len()`.
struct Chunk<'a> {
    /// Index of the chunk's first particle.
    i0: usize,
    /// Positions and velocities at t^n, updated in place to t^{n+1}.
    x: &'a mut [f64],
    z: &'a mut [f64],
    u: &'a mut [f64],
    w: &'a mut [f64],
    /// Corrected velocities u^{n+1} before containment.
    u_next: &'a [f64],
    w_next: &'a [f64],
    /// Wall pair forces on the particles, per unit breadth (N/m).
    wall_force_x: &'a [f64],
    wall_force_z: &'a [f64],
}

impl Chunk<'_> {
    /// New positions and velocities in place, containment, and the chunk's sums.
    fn finish<const REFLECTION: bool>(
        self,
        containment: &Containment,
        domain: &Domain,
        dt: f64,
        stretch: Stretch,
    ) -> ChunkSums {
        let Chunk {
            i0,
            x,
            z,
            u,
            w,
            u_next,
            w_next,
            wall_force_x,
            wall_force_z,
        } = self;
        let mut part = ChunkSums {
            wall_force_x: wall_force_x.iter().sum(),
            wall_force_z: wall_force_z.iter().sum(),
            ..ChunkSums::default()
        };
        for k in 0..x.len() {
            if containment.is_lost(x[k], z[k]) {
                // a particle past the wall layers (no reflection) is out of the liquid for
                // good: parked where it left, at rest, out of the forces and the time-step limit.
                u[k] = 0.0;
                w[k] = 0.0;
                part.lost += 1;
                continue;
            }
            let (mut un, mut wn) = (u_next[k], w_next[k]);
            let mut xn = x[k] + 0.5 * dt * (u[k] + un);
            let mut zn = z[k] + 0.5 * dt * (w[k] + wn);
            zn += stretch.rate * (zn - stretch.anchor);
            if !(xn.is_finite() && zn.is_finite() && un.is_finite() && wn.is_finite()) {
                part.error = Some(format!(
                    "non-finite state of fluid particle {} (x = {xn}, z = {zn}, u = {un}, w = {wn}): the step diverged",
                    i0 + k
                ));
                return part;
            }
            if !domain.contains(xn, zn) {
                part.error = Some(format!(
                    "fluid particle {} would move to (x, z) = ({xn:.4}, {zn:.4}) m at (u, w) = \
                     ({un:.3}, {wn:.3}) m/s, outside the simulated domain ({domain}): liquid \
                     thrown above 10 H over an open tank, or the step diverged",
                    i0 + k
                ));
                return part;
            }
            if REFLECTION && containment.reflect(&mut xn, &mut zn, &mut un, &mut wn) {
                part.reflections += 1;
            }
            part.momentum_x += un - u[k];
            part.momentum_z += wn - w[k];
            let s2 = un * un + wn * wn;
            if s2 > part.max_speed2 {
                part.max_speed2 = s2;
                part.fastest = i0 + k;
            }
            x[k] = xn;
            z[k] = zn;
            u[k] = un;
            w[k] = wn;
        }
        part
    }
}
