//! The explicit pressure update: one fused pass over the fluid at x* giving the free-surface
//! density (docs/model.md#d9-free-surface), the divergence of u* and the intermediate density
//! (docs/model.md#d6-intermediate-density), the blended source
//! (docs/model.md#d7-pressure-poisson-equation) and one explicit Jacobi update of the PPE
//! (docs/model.md#d8-explicit-pressure-update).

use crate::blocks;
use crate::fluid::{Predicted, WallParticles};
use crate::neighbours::{at, Fused};
use crate::params::Parameters;
use rayon::prelude::*;

/// P^{n+1} of every fluid particle into `pressure_next` from P^n (`pressure`), the predicted
/// state and the walls of the step, visiting (and so filling) the fluid–fluid list `ff` and
/// the fluid–wall list `fw`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn explicit_update(
    p: &Parameters,
    dt: f64,
    predicted: &[Predicted],
    pressure: &[f64],
    walls: &WallParticles,
    ff: &Fused<'_>,
    fw: &Fused<'_>,
    pressure_next: &mut [f64],
) {
    let (wx, wz, wu, ww, wp) = (&walls.x, &walls.z, &walls.u, &walls.w, &walls.pressure);
    let (m, rho0) = (p.particle_mass, p.rest_density);
    let w0 = p.kernel.w(0.0);
    let kc = 2.0 * m / (rho0 * rho0); // 8 m / (rho_i + rho_j)^2 with rho = rho0
    let inv_dt = 1.0 / dt;
    let inv_dt2 = inv_dt * inv_dt;
    let n = pressure_next.len();
    pressure_next
        .par_iter_mut()
        .enumerate()
        .with_min_len(blocks::min_len(n))
        .for_each(|(i, pn)| {
            let [xi, zi, ui, wi] = predicted[i];
            let (mut sw, mut sdiv, mut sc, mut scp) = (w0, 0.0, 0.0, 0.0);
            // SAFETY (both visits): each particle is visited once, by the thread of its block;
            // list indices are within the fluid and wall arrays (`at`).
            unsafe {
                ff.visit(i, |j, w, grad, lap| {
                    let ([xj, zj, uj, wj], pj) = (at(predicted, j), at(pressure, j));
                    let dx = xi - xj;
                    let dz = zi - zj;
                    sw += w;
                    sdiv += ((ui - uj) * dx + (wi - wj) * dz) * grad;
                    let cij = kc * lap;
                    sc += cij;
                    scp += cij * pj;
                });
                fw.visit(i, |j, w, grad, lap| {
                    let dx = xi - at(wx, j);
                    let dz = zi - at(wz, j);
                    sw += w;
                    sdiv += ((ui - at(wu, j)) * dx + (wi - at(ww, j)) * dz) * grad;
                    let cij = kc * lap;
                    sc += cij;
                    scp += cij * at(wp, j);
                });
            }
            let rho_num = m * sw;
            let div = -m * sdiv / rho0;
            let src = p.ppe_source(rho_num, div, dt, inv_dt, inv_dt2);
            *pn = if rho_num < p.free_surface_density || sc <= 0.0 {
                0.0
            } else {
                ((scp - src) / sc).max(0.0)
            };
        });
}
