//! Velocity correction (docs/model.md#d10-correction-and-position-update) with the symmetric
//! pressure gradient (docs/model.md#d3-pressure-gradient), and the per-particle force of the
//! walls' pressure pairs, whose reaction is the wall part of the tank force
//! (docs/model.md#d13-tank-force).
//!
//! The correction of a particle reads only the predicted state, P^{n+1} and the walls, none of
//! which the end of the step changes, so it runs inside the end of the step's chunks
//! ([`super::finish`]): one parallel loop for both.

use crate::fluid::{Predicted, WallParticles};
use crate::neighbours::{at, HalfSums, List, PairTerm};
use crate::params::Parameters;
use std::ops::Range;

/// What the correction reads: the step size, P^{n+1}, the predicted state, the walls of the
/// step, the fluid–fluid pressure-gradient sums ([`GradientPairs`]) and the fluid–wall list.
#[derive(Clone, Copy)]
pub(crate) struct Correction<'a> {
    /// Parameters of the run.
    pub p: &'a Parameters,
    /// Step size (s).
    pub dt: f64,
    /// P^{n+1} of the fluid (Pa).
    pub pressure: &'a [f64],
    /// Predicted state [x*, z*, u*, w*] of the fluid.
    pub predicted: &'a [Predicted],
    /// The walls with their pressures from P^{n+1}.
    pub walls: &'a WallParticles,
    /// Fluid–fluid sums of the last pass of [`GradientPairs`].
    pub ff: HalfSums<'a, 2>,
    /// Fluid–wall list of the step.
    pub fw: &'a List,
}

/// The corrected velocities and wall pair forces of one run of particles.
pub(crate) struct Corrected<'a> {
    /// u^{n+1} (m/s) before containment.
    pub u_next: &'a mut [f64],
    /// w^{n+1} (m/s) before containment.
    pub w_next: &'a mut [f64],
    /// Force per unit breadth of the wall pressure pairs on each particle, x (N/m).
    pub wall_force_x: &'a mut [f64],
    /// As `wall_force_x`, z.
    pub wall_force_z: &'a mut [f64],
}

impl Correction<'_> {
    /// `u^{n+1} = u* - dt grad P^{n+1} / rho0` of the particles `range` into `out`, with the
    /// wall pair forces. `BUFFER_ZONE` (scene `containment.buffer_zone`,
    /// docs/model.md#d15-containment): a fluid particle moving away from a wall particle takes
    /// no pressure from it.
    pub(crate) fn run<const BUFFER_ZONE: bool>(&self, range: Range<usize>, out: Corrected<'_>) {
        let Correction {
            p,
            dt,
            pressure,
            predicted,
            walls,
            ff,
            fw,
        } = *self;
        let (wx, wz, wp) = (&walls.x, &walls.z, &walls.pressure);
        let m = p.particle_mass;
        let km = m / (p.rest_density * p.rest_density);
        let Corrected {
            u_next,
            w_next,
            wall_force_x,
            wall_force_z,
        } = out;
        let outs = u_next
            .iter_mut()
            .zip(w_next.iter_mut())
            .zip(wall_force_x.iter_mut().zip(wall_force_z.iter_mut()));
        for (i, ((un, wn), (fx, fz))) in range.zip(outs) {
            let ([xi, zi, us, ws], pi) = (predicted[i], pressure[i]);
            let [gx, gz] = ff.of(i);
            let (mut hx, mut hz) = (0.0, 0.0);
            for nb in fw.of(i) {
                let j = nb.j as usize;
                // SAFETY: list indices are within the wall arrays (`at`).
                let ([xj, zj], pj) = unsafe { ([at(wx, j), at(wz, j)], at(wp, j)) };
                let dx = xi - xj;
                let dz = zi - zj;
                if BUFFER_ZONE && us * dx + ws * dz > 0.0 {
                    continue;
                }
                let s = (pi + pj) * nb.grad_factor();
                hx += s * dx;
                hz += s * dz;
            }
            *un = us - dt * km * (gx + hx);
            *wn = ws - dt * km * (gz + hz);
            // reaction on the walls: + m * (grad P / rho)_wall-part
            *fx = m * km * hx;
            *fz = m * km * hz;
        }
    }
}

/// The fluid–fluid sums of the symmetric pressure gradient: sum_j (P_i + P_j) x_ij (1/r) dW/dr
/// (docs/model.md#d3-pressure-gradient), antisymmetric in i, j.
#[derive(Clone, Copy)]
pub(crate) struct GradientPairs<'a> {
    /// Predicted state [x*, z*, u*, w*] of the fluid.
    pub predicted: &'a [Predicted],
    /// P^{n+1} of the fluid (Pa).
    pub pressure: &'a [f64],
}

impl PairTerm<2> for GradientPairs<'_> {
    type Own = [f64; 3];
    #[inline(always)]
    fn own(&self, i: usize) -> [f64; 3] {
        let [x, z, _, _] = self.predicted[i];
        [x, z, self.pressure[i]]
    }
    #[inline(always)]
    fn pair(
        &self,
        &[xi, zi, pi]: &[f64; 3],
        j: usize,
        _: f64,
        f: f64,
        _: f64,
    ) -> ([f64; 2], [f64; 2]) {
        // SAFETY: pair indices are within the fluid arrays (`at`).
        let ([xj, zj, _, _], pj) = unsafe { (at(self.predicted, j), at(self.pressure, j)) };
        let s = (pi + pj) * f;
        let (gx, gz) = (s * (xi - xj), s * (zi - zj));
        ([gx, gz], [-gx, -gz])
    }
}
