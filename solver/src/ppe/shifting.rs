//! Particle shifting (Fickian, Lind et al. 2012) with the velocity-scaled coefficient of Skillen
//! et al. (2013) and the free-surface correction of Lind et al. / Khayyer et al. (2017):
//!
//! ```text
//! ∇C_i = Σ_j V_j (1 + R (W_ij / W(dp))^4) ∇_i W_ij     (fluid and wall neighbours, R = 0.2)
//! δr_i = −A h |u_i| dt ∇C_i,   |δr_i| <= 0.1 dp
//! δr_i ← (I − n_i n_iᵀ) δr_i  where the support reaches the free surface (no normal shift)
//! ```
//!
//! The particles drift down the concentration gradient, away from clusters and into gaps, so the
//! arrangement stays regular without the symmetric gradient's P_i Σ ∇W term (which pushes the
//! surface particles outward); at rest (u = 0) nothing moves. The kernel quantities are those
//! of the step's lists (at x*, within O(dt |Δu|) of the new positions).

use super::Converged;
use crate::containment::Containment;
use crate::fluid::Predicted;
use crate::neighbours::{at, Neighbours};
use crate::params::Parameters;
use rayon::prelude::*;

/// Weight R of the anti-clustering term (Monaghan 2000's tensile-instability correction, as used
/// in the shifting gradient by Lind et al. 2012).
const ANTI_CLUSTER: f64 = 0.2;

/// Largest shift per step, in particle spacings.
const MAX_SHIFT_DP: f64 = 0.1;

/// What shifting reads and moves.
pub(crate) struct Shift<'a> {
    /// The solver's parameters.
    pub params: &'a Parameters,
    /// The tank's containment (its walls and lid bound the shifts).
    pub containment: &'a Containment,
    /// Time step (s).
    pub dt: f64,
    /// [x*, z*, u*, w*]: the positions the lists were built at.
    pub predicted: &'a [Predicted],
    pub wx: &'a [f64],
    pub wz: &'a [f64],
    /// New positions (shifted in place) and velocities.
    pub x: &'a mut [f64],
    pub z: &'a mut [f64],
    pub u: &'a [f64],
    pub w: &'a [f64],
}

pub(super) fn apply(stage: &Converged, nl: &Neighbours, s: Shift<'_>) {
    let c = s.params;
    let (ff, fw) = (&nl.ff, &nl.fw);
    let vol = c.particle_mass / c.rest_density;
    let coef = stage.opts.shifting * c.smoothing_length * s.dt;
    let inv_wdp = 1.0 / stage.w_dp;
    let cap = MAX_SHIFT_DP * stage.dp;
    let void = stage.voids();
    let (star, wx, wz, u, w) = (s.predicted, s.wx, s.wz, s.u, s.w);
    let (l, top) = (c.tank_length, s.containment.ceiling_height());
    let n = s.x.len();
    s.x.par_iter_mut()
        .zip(s.z.par_iter_mut())
        .enumerate()
        .with_min_len(crate::blocks::min_len(n))
        .for_each(|(i, (x, z))| {
            let speed = (u[i] * u[i] + w[i] * w[i]).sqrt();
            if speed == 0.0 {
                return;
            }
            let dcoef = coef * speed;
            let [xi, zi, _, _] = star[i];
            let (mut cx, mut cz) = (0.0, 0.0);
            let mut add = |dx: f64, dz: f64, wgt: f64, f: f64| {
                let r = wgt * inv_wdp;
                let r2 = r * r;
                let k = vol * (1.0 + ANTI_CLUSTER * r2 * r2) * f;
                cx += k * dx;
                cz += k * dz;
            };
            for nb in ff.of(i) {
                // SAFETY: list indices are within the fluid arrays (`at`).
                let [xj, zj, _, _] = unsafe { at(star, nb.j as usize) };
                add(xi - xj, zi - zj, nb.kernel(), nb.grad_factor());
            }
            for nb in fw.of(i) {
                let j = nb.j as usize;
                // SAFETY: list indices are within the wall arrays (`at`).
                let (xj, zj) = unsafe { (at(wx, j), at(wz, j)) };
                add(xi - xj, zi - zj, nb.kernel(), nb.grad_factor());
            }
            let (mut dx, mut dz) = (-dcoef * cx, -dcoef * cz);
            let v = void[i];
            if v.inv_s > 0.0 {
                let dn = dx * v.n[0] + dz * v.n[1];
                dx -= dn * v.n[0];
                dz -= dn * v.n[1];
            }
            let d = (dx * dx + dz * dz).sqrt();
            if d > cap {
                dx *= cap / d;
                dz *= cap / d;
            }
            let (xn, zn) = (*x + dx, *z + dz);
            // never shift a particle out of the tank (nor one already outside)
            if (0.0..=l).contains(&xn) && zn >= 0.0 && zn <= top && (0.0..=l).contains(x) {
                *x = xn;
                *z = zn;
            }
        });
}
