//! Wall particles of the step (docs/model.md#d11-walls): free-slip dummy velocity from the
//! predicted fluid velocity (support q <= q_b) and the Adami pressure, first from P^n, then
//! from P^{n+1}.

use super::BodyForce;
use crate::blocks;
use crate::fluid::{Predicted, WallParticles};
use crate::neighbours::{at, Fused, List};
use crate::params::Parameters;
use crate::scene::PressureScheme;
use rayon::prelude::*;

/// Wall velocities from u* and wall pressures from P^n (`pressure`), visiting (and so filling)
/// the wall–fluid list `wf`; keeps each wall's kernel sum and body-force term for
/// [`pressure_from_fluid`].
///
/// The normal component is reflected about the uniform body-force increment dt (g - a):
/// `u_w = u~ - 2 ((u~ - dt b) . n) n`. A uniform field is divergence-free and its wall
/// condition is already carried by the body-force term of the Adami pressure (Neumann
/// condition); reflecting it as well made the discrete hydrostatic state inconsistent (a
/// spurious compression source at every wall each step: measured, the bottom pressure crept
/// up 10 % and the column rose ~1 dp in 4 s at rest).
pub(crate) fn velocity_and_pressure(
    p: &Parameters,
    dt: f64,
    body: BodyForce,
    predicted: &[Predicted],
    pressure: &[f64],
    walls: &mut WallParticles,
    wf: &Fused<'_>,
) {
    let (bx, bz) = (body.x, body.z);
    let rho0 = p.rest_density;
    let rq2 = p.wall_velocity_reach.powi(2);
    let converged = p.pressure == PressureScheme::Converged;
    let n = walls.len();
    let WallParticles {
        x: wx,
        z: wz,
        normal_x,
        normal_z,
        pressure: wp,
        u: wu,
        w: ww,
        weight_sum,
        body_sum,
    } = walls;
    let (wx, wz, nx, nz) = (&*wx, &*wz, &*normal_x, &*normal_z);
    wp.par_iter_mut()
        .zip(wu.par_iter_mut().zip(ww.par_iter_mut()))
        .zip(weight_sum.par_iter_mut().zip(body_sum.par_iter_mut()))
        .enumerate()
        .with_min_len(blocks::min_len(n))
        .for_each(|(k, ((wp, (wu, ww)), (weight_sum, body_sum)))| {
            let (mut sw, mut spw, mut sxw, mut szw) = (0.0, 0.0, 0.0, 0.0);
            let (mut svw, mut su, mut sv) = (0.0, 0.0, 0.0);
            let visit = |j: usize, w: f64, _: f64, _: f64| {
                // SAFETY: list indices are within the fluid arrays (`at`).
                let ([xj, zj, uj, wj], pj) = unsafe { (at(predicted, j), at(pressure, j)) };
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
            *weight_sum = sw;
            if sw > 0.0 {
                *body_sum = rho0 * (bx * sxw + bz * szw);
                *wp = ((spw + *body_sum) / sw).max(0.0);
            } else {
                *body_sum = 0.0;
                *wp = 0.0;
            }
            if svw > 0.0 {
                let (ux, uz) = (su / svw, sv / svw);
                let un = (ux - dt * bx) * nx[k] + (uz - dt * bz) * nz[k];
                *wu = ux - 2.0 * un * nx[k];
                *ww = uz - 2.0 * un * nz[k];
            } else {
                // no fluid within the velocity support: u = 0. Measured alternatives (the
                // body-force increment, or the full-support average) made the column compress
                // slowly at rest (bottom pressure -3.8 % over 60 s); u = 0 holds it.
                // The converged scheme resolves the divergence this leaves at the wall
                // every step: it takes the uniform body-force increment, divergence-free.
                (*wu, *ww) = if converged {
                    (dt * bx, dt * bz)
                } else {
                    (0.0, 0.0)
                };
            }
        });
}

/// Wall pressures from the updated fluid pressure P^{n+1} (`pressure`), with the kernel sums
/// and body-force terms of [`velocity_and_pressure`] and the filled wall–fluid list `wf`.
pub(crate) fn pressure_from_fluid(pressure: &[f64], wf: &List, walls: &mut WallParticles) {
    let n = walls.len();
    let (weight_sum, body_sum) = (&walls.weight_sum, &walls.body_sum);
    walls
        .pressure
        .par_iter_mut()
        .enumerate()
        .with_min_len(blocks::min_len(n))
        .for_each(|(k, wp)| {
            if weight_sum[k] > 0.0 {
                // SAFETY: list indices are within the fluid arrays (`at`).
                let spw: f64 = wf
                    .of(k)
                    .iter()
                    .map(|nb| unsafe { at(pressure, nb.j as usize) } * nb.kernel())
                    .sum();
                *wp = ((spw + body_sum[k]) / weight_sum[k]).max(0.0);
            } else {
                *wp = 0.0;
            }
        });
}
