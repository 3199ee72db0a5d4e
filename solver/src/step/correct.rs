//! Velocity correction (docs/model.md#d10-correction-and-position-update) with the symmetric
//! pressure gradient (docs/model.md#d3-pressure-gradient), and the per-particle force of the
//! walls' pressure pairs, whose reaction is the wall part of the tank force
//! (docs/model.md#d13-tank-force).

use crate::blocks;
use crate::fluid::{Predicted, StepScratch, WallParticles};
use crate::neighbours::{at, List};
use crate::params::Parameters;
use rayon::prelude::*;

/// `u^{n+1} = u* - dt grad P^{n+1} / rho0` into the scratch's `u_next`, `w_next`, with the
/// wall pair forces into its `wall_force_x`, `wall_force_z` (the predicted state is the
/// scratch's). `BUFFER_ZONE` (scene `containment.buffer_zone`, docs/model.md#d15-containment):
/// a fluid particle moving away from a wall particle takes no pressure from it.
pub(crate) fn correct<const BUFFER_ZONE: bool>(
    p: &Parameters,
    dt: f64,
    pressure: &[f64],
    walls: &WallParticles,
    ff: &List,
    fw: &List,
    scratch: &mut StepScratch,
) {
    let (wx, wz, wp) = (&walls.x, &walls.z, &walls.pressure);
    let m = p.particle_mass;
    let km = m / (p.rest_density * p.rest_density);
    let StepScratch {
        predicted,
        u_next,
        w_next,
        wall_force_x,
        wall_force_z,
        ..
    } = scratch;
    let predicted: &[Predicted] = predicted;
    let n = predicted.len();
    u_next
        .par_iter_mut()
        .zip(w_next.par_iter_mut())
        .zip(wall_force_x.par_iter_mut().zip(wall_force_z.par_iter_mut()))
        .enumerate()
        .with_min_len(blocks::min_len(n))
        .for_each(|(i, ((un, wn), (fx, fz)))| {
            let ([xi, zi, us, ws], pi) = (predicted[i], pressure[i]);
            let (mut gx, mut gz) = (0.0, 0.0);
            for nb in ff.of(i) {
                let j = nb.j as usize;
                // SAFETY: list indices are within the fluid arrays (`at`).
                let ([xj, zj, _, _], pj) = unsafe { (at(predicted, j), at(pressure, j)) };
                let s = (pi + pj) * nb.grad_factor();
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
        });
}
