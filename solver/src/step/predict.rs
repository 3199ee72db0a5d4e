//! Prediction (docs/model.md#d5-prediction): `u* = u + dt (nu lap u + g - a + f_screen/m)`,
//! `x* = x + dt u*`.
//!
//! The viscous sum reuses the previous step's pairs (evaluated at x*_{n-1}, which differs
//! from x^n by O(dt² |du/dt|)), each pair once ([`Viscous`]); free-slip walls take no viscous
//! pairs (Adami 2012).

use super::BodyForce;
use crate::blocks;
use crate::fluid::{FluidState, Predicted};
use crate::neighbours::{at, HalfSums, Moves, PairTerm};
use crate::params::Parameters;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

/// The predicted state of every fluid particle into `predicted` and the state's
/// [`FluidState::predicted_x`], [`FluidState::predicted_z`], with the positions packed into
/// `packed` for the neighbour lists; true when the lists need new candidates
/// ([`Moves::record`]). `VISCOUS`: with the viscous term (nu > 0,
/// docs/model.md#d4-laplacian-and-viscosity), whose pair sums `viscous` the last pass of
/// [`Viscous`] left; `SCREENS`: with the screens' reaction `screen_accel_x`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn predict<const VISCOUS: bool, const SCREENS: bool>(
    p: &Parameters,
    fluid: &mut FluidState,
    viscous: HalfSums<'_, 2>,
    (packed, moves): (&mut [[f64; 2]], Moves<'_>),
    screen_accel_x: &[f64],
    dt: f64,
    body: BodyForce,
    predicted: &mut [Predicted],
) -> bool {
    let FluidState {
        x,
        z,
        u,
        w,
        predicted_x,
        predicted_z,
        ..
    } = fluid;
    let (x, z, u, w) = (&*x, &*z, &*u, &*w);
    // nu lap u (Morris): 4 m nu / (2 rho0) * x.gradW / (r^2 + eta^2) = -(2 m nu / rho0) c_ij,
    // with the pair factor c_ij of the list built at x*_{n-1} (differs from x^n by O(dt^2)).
    let kv = 2.0 * p.particle_mass * p.viscosity / p.rest_density;
    let moved = AtomicBool::new(false);
    predicted_x
        .par_iter_mut()
        .zip(predicted_z.par_iter_mut())
        .zip(predicted.par_iter_mut().zip(packed.par_iter_mut()))
        .enumerate()
        .with_min_len(blocks::min_len(x.len()))
        .for_each(|(i, ((xs, zs), (star, packed)))| {
            let (mut lu, mut lw) = (0.0, 0.0);
            if VISCOUS {
                let [su, sw] = viscous.of(i);
                lu = kv * su;
                lw = kv * sw;
            }
            let extra = if SCREENS { screen_accel_x[i] } else { 0.0 };
            let us = u[i] + dt * (lu + body.x + extra);
            let ws = w[i] + dt * (lw + body.z);
            *xs = x[i] + dt * us;
            *zs = z[i] + dt * ws;
            *star = [*xs, *zs, us, ws];
            if moves.record(i, packed, *xs, *zs) {
                moved.store(true, Ordering::Relaxed);
            }
        });
    moved.into_inner()
}

/// The viscous pair sums of the prediction: `-sum_j c_ij (u_i - u_j)` and the same for w, with
/// the Laplacian factors c_ij of the last evaluated pairs, before the factor 2 m nu / rho0.
#[derive(Clone, Copy)]
pub(crate) struct Viscous<'a> {
    /// Horizontal velocity u^n (m/s).
    pub u: &'a [f64],
    /// Vertical velocity w^n (m/s).
    pub w: &'a [f64],
}

impl PairTerm<2> for Viscous<'_> {
    type Own = [f64; 2];
    #[inline(always)]
    fn own(&self, i: usize) -> [f64; 2] {
        [self.u[i], self.w[i]]
    }
    #[inline(always)]
    fn pair(&self, &[ui, wi]: &[f64; 2], j: usize, _: f64, _: f64, c: f64) -> ([f64; 2], [f64; 2]) {
        // SAFETY: pair indices are within the fluid arrays (`at`).
        let (uj, wj) = unsafe { (at(self.u, j), at(self.w, j)) };
        let (du, dw) = (c * (ui - uj), c * (wi - wj));
        ([-du, -dw], [du, dw])
    }
}
