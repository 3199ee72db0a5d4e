//! The converged pressure step (scene `numerics.pressure = "converged"`): the PPE solved to a
//! tolerance every step, with the free-surface condition P = 0 placed at the real surface, a
//! well-balanced body force, and particle shifting.
//!
//! Replaces the explicit scheme's single Jacobi update (D8) and its surface rule (D9); the
//! prediction (D5), walls (D11), screens, the symmetric pressure gradient of the correction (D3,
//! D10) and the position update are shared. Per step:
//!
//! 1. **Well-balanced body force** (first pass, filling the step's neighbour lists): where the
//!    kernel support is full, the body force b is replaced by the same discrete gradient the
//!    pressure gets, applied to the hydrostatic field P_h = ρ0 b·(x − x0) / b_full (x0 the centre
//!    of the still surface, b_full the lattice's gradient moment) less a uniform background
//!    P_bg = ρ0 |b| dp: b_d,i = Σ_j m (Q_i + Q_j)/ρ0² ∇_i W_ij with Q = P_h − P_bg. The liquid is
//!    then driven by the symmetric gradient of P − P_h + P_bg: the dynamic pressure and a small
//!    uniform background that keeps the particles ordered. With b itself, the symmetric
//!    gradient's P_i Σ_j ∇W_ij term (its particle-ordering part) scales with the hydrostatic
//!    pressure, and the arrangement's resistance to deformation stiffens small waves: measured,
//!    the free-sloshing period of a 2–3 mm wave was 5–6 % short at dp = 5–10 mm
//!    (docs/investigations/v3-free-sloshing-frequency.md).
//! 2. **Assembly** (one pass at x*): the D7 source from div u* (D6), the D4/D8 Laplacian
//!    coefficients A_ij, the kernel-sum ratio rhat (fluid + wall) and the Laplacian moment
//!    M_i = Σ_j A_ij x_ji.
//! 3. **Free surface** ([`surface`]): s_i, the distance to the real surface (dp/2 above the top
//!    row), from rhat. The void beyond the support is filled with ghosts carrying the linear
//!    extrapolation that vanishes at the surface, P_g = P_i (1 − n·x_ji / s_i), n = −M_i/|M_i|;
//!    their part of the Laplacian row is D_i P_i with D_i = |M_i| / s_i (the void's moment is −M_i:
//!    a full lattice's vanishes). Exact for the hydrostatic field on the lattice.
//! 4. **Solve** ([`krylov`]): Σ_f A_if (P_i − P_f) + Σ_w A_iw (P_i − P_w) + D_i P_i = −src_i with
//!    the Adami wall pressure P_w = Σ_f E_wf P_f + β_w (D11, linear in P, not clipped), by
//!    Jacobi-preconditioned BiCGSTAB warm-started from P^n, to ||r|| <= tol ||b||.
//! 5. **Shifting** (after the position update, [`shifting`]).

mod krylov;
mod shifting;
mod surface;

use crate::fluid::Predicted;
use crate::kernel::Wendland;
use crate::memory::{self, OutOfMemory};
use crate::neighbours::{at, List, Nb, Neighbours};
use crate::params::Parameters;
use crate::scene::{ConvergedOptions, DensityOption};
use krylov::{Krylov, Operator, Outcome};
use rayon::prelude::*;
pub(crate) use shifting::Shift;
use surface::{SurfaceTable, VOID_GATE};

/// Width in rhat over which the well-balanced body force is faded in below [`VOID_GATE`].
const BALANCE_RAMP: f64 = 0.001;

/// The uniform background pressure of the well-balanced force, in ρ0 |b| dp.
const BACKGROUND_DP: f64 = 1.0;

/// Time scale τ of the PPE source's density term α (ρ0 − ρ*)/(ρ0 τ²), s (see [`source`]): the
/// `accurate` preset's step, at which the term is D7's α (ρ0 − ρ*)/(ρ0 dt²).
const DENSITY_TIME: f64 = 2.0e-3;

/// Free-surface geometry of one fluid particle, zero for an interior particle.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Void {
    /// Outward unit normal n_i.
    pub n: [f64; 2],
    /// 1 / s_i (0 in the interior: no void correction).
    pub inv_s: f64,
}

/// Solver statistics of the converged pressure step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PpeStats {
    /// Steps solved.
    pub solves: u64,
    /// Krylov iterations summed over the steps.
    pub iterations: u64,
    /// Most iterations of one step.
    pub max_iterations: u64,
    /// Residual of the last solve over its right-hand side.
    pub last_residual: f64,
}

/// The converged pressure stage: options, the surface table and per-step scratch.
pub(crate) struct Converged {
    opts: ConvergedOptions,
    table: SurfaceTable,
    /// Wendland kernel value at one spacing, W(dp) (shifting's anti-clustering term).
    w_dp: f64,
    dp: f64,
    /// Kernel-sum ratio of each fluid particle at x* (fluid + wall, itself included).
    rhat: Vec<f64>,
    diag: Vec<f64>,
    inv_diag: Vec<f64>,
    fixed: Vec<bool>,
    rhs: Vec<f64>,
    void: Vec<Void>,
    /// Adami wall pressure without its body-force part, per wall (operator scratch).
    pw_lin: Vec<f64>,
    krylov: Krylov,
    /// Statistics since the solver was built.
    pub stats: PpeStats,
}

/// Wall particles' data the step reads (D11).
pub(crate) struct Walls<'a> {
    pub x: &'a [f64],
    pub z: &'a [f64],
    pub u: &'a [f64],
    pub w: &'a [f64],
    /// Σ_f W_wf and the Adami body term ρ0 b·Σ_f x_wf W_wf of each wall.
    pub sum: &'a [f64],
    pub body: &'a [f64],
}

/// What one converged pressure step reads and writes.
pub(crate) struct Step<'a> {
    /// The solver's parameters.
    pub params: &'a Parameters,
    pub dt: f64,
    /// Body force per unit mass in the tank frame (D5), m/s2.
    pub b: [f64; 2],
    /// [x*, z*, u*, w*] of the fluid particles (u* rebalanced in place).
    pub predicted: &'a mut [Predicted],
    /// Scratch for the rebalanced u*, w* of each particle (m/s).
    pub balanced_u: &'a mut [f64],
    /// As `balanced_u`, vertical.
    pub balanced_w: &'a mut [f64],
    pub walls: Walls<'a>,
    /// Pressures: P^n in (warm start), P^{n+1} out; wall pressures out.
    pub p: &'a mut [f64],
    pub wp: &'a mut [f64],
}

impl Converged {
    /// Stage for `nf` fluid and `nw` wall particles at spacing dp.
    pub fn new(
        opts: &ConvergedOptions,
        kernel: &Wendland,
        dp: f64,
        nf: usize,
        nw: usize,
    ) -> Result<Self, OutOfMemory> {
        const WHAT: &str = "the converged pressure stage";
        Ok(Converged {
            opts: opts.clone(),
            table: SurfaceTable::new(kernel, dp),
            w_dp: kernel.w(dp),
            dp,
            rhat: memory::filled(nf, 0.0, WHAT)?,
            diag: memory::filled(nf, 0.0, WHAT)?,
            inv_diag: memory::filled(nf, 0.0, WHAT)?,
            fixed: memory::filled(nf, false, WHAT)?,
            rhs: memory::filled(nf, 0.0, WHAT)?,
            void: memory::filled(nf, Void::default(), WHAT)?,
            pw_lin: memory::filled(nw, 0.0, WHAT)?,
            krylov: Krylov::new(nf)?,
            stats: PpeStats::default(),
        })
    }

    /// Steps 1–4: rebalance u*, assemble, solve for P^{n+1} and the wall pressures. Err when the
    /// solve does not reach its tolerance.
    pub fn pressure_step(&mut self, nl: &mut Neighbours, mut st: Step<'_>) -> Result<(), String> {
        self.balance(nl, &mut st);
        self.assemble(nl, &st);
        let Step {
            params: c,
            walls,
            p,
            wp,
            ..
        } = st;
        let mut op = Ppe {
            ff: &nl.ff,
            fw: &nl.fw,
            wf: &nl.wf,
            kc: 2.0 * c.particle_mass / (c.rest_density * c.rest_density),
            diag: &self.diag,
            inv: &self.inv_diag,
            fixed: &self.fixed,
            wsum: walls.sum,
            pw_lin: &mut self.pw_lin,
        };
        let out: Outcome = self.krylov.solve(
            &mut op,
            &self.rhs,
            p,
            self.opts.tolerance,
            self.opts.max_iterations,
        );
        self.stats.solves += 1;
        self.stats.iterations += out.iterations as u64;
        self.stats.max_iterations = self.stats.max_iterations.max(out.iterations as u64);
        self.stats.last_residual = out.residual;
        if !out.converged {
            return Err(format!(
                "the pressure solve did not converge: residual {:.3e} of the right-hand side after {} iterations (numerics.converged.tolerance = {:.1e}, max_iterations = {})",
                out.residual, out.iterations, self.opts.tolerance, self.opts.max_iterations
            ));
        }
        for (p, &f) in p.iter_mut().zip(&self.fixed) {
            if f {
                *p = 0.0;
            }
        }
        // wall pressures of the solution (D11, with the body-force part; not clipped: above the
        // surface they continue the hydrostatic line below zero, as the ghosts do)
        op.wall_pressures(p);
        let pw = &self.pw_lin;
        wp.par_iter_mut()
            .enumerate()
            .with_min_len(crate::blocks::min_len(pw.len()))
            .for_each(|(k, wp)| {
                *wp = if walls.sum[k] > 0.0 {
                    pw[k] + walls.body[k] / walls.sum[k]
                } else {
                    0.0
                };
            });
        Ok(())
    }

    /// Step 1: the well-balanced body force (see the module doc) added to u*, and rhat.
    fn balance(&mut self, nl: &mut Neighbours, st: &mut Step<'_>) {
        let c = st.params;
        let [ff, fw, _] = nl.fused();
        let (star, wl) = (&*st.predicted, &st.walls);
        let km = c.particle_mass / (c.rest_density * c.rest_density);
        let full = c.rest_density * c.lattice_sum;
        let w0 = c.kernel.w(0.0);
        let [bx, bz] = st.b;
        let scale = c.rest_density / self.table.b_full;
        let (x0, z0) = (0.5 * c.tank_length, c.still_depth);
        let background = BACKGROUND_DP * c.rest_density * (bx * bx + bz * bz).sqrt() * self.dp;
        let q = |x: f64, z: f64| scale * (bx * (x - x0) + bz * (z - z0)) - background;
        let dt = st.dt;
        let n = star.len();
        st.balanced_u
            .par_iter_mut()
            .zip(st.balanced_w.par_iter_mut())
            .zip(self.rhat.par_iter_mut())
            .enumerate()
            .with_min_len(crate::blocks::min_len(n))
            .for_each(|(i, ((us, ws), rhat))| {
                let [xi, zi, ui, wi] = star[i];
                (*us, *ws) = (ui, wi);
                let qi = q(xi, zi);
                let (mut gx, mut gz, mut sw) = (0.0, 0.0, w0);
                // SAFETY (both visits): each particle is visited once, by the thread of its block;
                // list indices are within the fluid and wall arrays (`at`).
                unsafe {
                    ff.visit(i, |j, w, f, _| {
                        let [xj, zj, _, _] = at(star, j);
                        let s = (qi + q(xj, zj)) * f;
                        gx += s * (xi - xj);
                        gz += s * (zi - zj);
                        sw += w;
                    });
                    fw.visit(i, |j, w, f, _| {
                        let (xj, zj) = (at(wl.x, j), at(wl.z, j));
                        let s = (qi + q(xj, zj)) * f;
                        gx += s * (xi - xj);
                        gz += s * (zi - zj);
                        sw += w;
                    });
                }
                *rhat = c.particle_mass * sw / full;
                let chi = ((*rhat - VOID_GATE) / BALANCE_RAMP + 1.0).clamp(0.0, 1.0);
                if chi > 0.0 {
                    *us += dt * chi * (km * gx - bx);
                    *ws += dt * chi * (km * gz - bz);
                }
            });
        let (us, ws) = (&*st.balanced_u, &*st.balanced_w);
        st.predicted
            .par_iter_mut()
            .enumerate()
            .with_min_len(crate::blocks::min_len(n))
            .for_each(|(i, s)| {
                s[2] = us[i];
                s[3] = ws[i];
            });
    }

    /// Steps 2–3: per-particle coefficients, source and free-surface geometry.
    fn assemble(&mut self, nl: &Neighbours, st: &Step<'_>) {
        let c = st.params;
        let (star, wl) = (&*st.predicted, &st.walls);
        let (ff, fw) = (&nl.ff, &nl.fw);
        let kc = 2.0 * c.particle_mass / (c.rest_density * c.rest_density);
        let dt = st.dt;
        let (inv_dt, inv_dt2) = (1.0 / dt, 1.0 / (dt * dt));
        let table = &self.table;
        let rhat = &self.rhat;
        // the density term's weight per step, α (dt/τ)² (at most 1: the whole error in one step)
        let blend = (self.opts.density_blend * (dt / DENSITY_TIME).powi(2)).min(1.0);
        let n = star.len();
        self.diag
            .par_iter_mut()
            .zip(self.inv_diag.par_iter_mut())
            .zip(self.fixed.par_iter_mut())
            .zip(self.rhs.par_iter_mut().zip(self.void.par_iter_mut()))
            .enumerate()
            .with_min_len(crate::blocks::min_len(n))
            .for_each(|(i, (((diag, inv), fixed), (rhs, void)))| {
                let own = star[i];
                let mut sums = RowSums::default();
                let mut swall = 0.0;
                for nb in ff.of(i) {
                    // SAFETY: list indices are within the fluid arrays (`at`).
                    sums.add(kc, own, unsafe { at(star, nb.j as usize) }, nb);
                }
                for nb in fw.of(i) {
                    let j = nb.j as usize;
                    // SAFETY: list indices are within the wall arrays (`at`).
                    let (xj, zj, uj, wj, sum, body) = unsafe {
                        (
                            at(wl.x, j),
                            at(wl.z, j),
                            at(wl.u, j),
                            at(wl.w, j),
                            at(wl.sum, j),
                            at(wl.body, j),
                        )
                    };
                    let a = sums.add(kc, own, [xj, zj, uj, wj], nb);
                    if sum > 0.0 {
                        swall += a * body / sum;
                    }
                }
                let RowSums {
                    div: sdiv,
                    diag: sa,
                    mx,
                    mz,
                } = sums;
                let rho_num = rhat[i] * c.rest_density * c.lattice_sum;
                let div = -c.particle_mass * sdiv / c.rest_density;
                let src = source(c, blend, rho_num, div, inv_dt, inv_dt2);
                let s = table.distance(rhat[i]);
                *fixed = s <= 0.0 || sa <= 0.0;
                let mnorm = (mx * mx + mz * mz).sqrt();
                *void = Void::default();
                let mut d = 0.0;
                if rhat[i] < VOID_GATE && mnorm > 0.0 && s > 0.0 {
                    d = mnorm / s;
                    void.n = [-mx / mnorm, -mz / mnorm];
                    void.inv_s = 1.0 / s;
                }
                if *fixed {
                    *diag = 1.0;
                    *inv = 1.0;
                    *rhs = 0.0;
                } else {
                    *diag = sa + d;
                    *inv = 1.0 / *diag;
                    *rhs = -src + swall;
                }
            });
    }

    /// Step 5: particle shifting of the new positions (see [`shifting`]).
    pub fn shift(&self, nl: &Neighbours, s: Shift<'_>) {
        if self.opts.shifting > 0.0 {
            shifting::apply(self, nl, s);
        }
    }

    /// Free-surface geometry of the last assembly.
    pub(crate) fn voids(&self) -> &[Void] {
        &self.void
    }
}

/// The sums of one row of the PPE over a particle's neighbours, fluid and wall alike.
#[derive(Clone, Copy, Default)]
struct RowSums {
    /// sum_j (u_i - u_j) . x_ij (1/r) dW/dr.
    div: f64,
    /// The row's diagonal: sum_j a_ij, a_ij = kc c_ij (m3/kg over m2).
    diag: f64,
    /// -sum_j a_ij x_ij: the direction of the void in a truncated support.
    mx: f64,
    mz: f64,
}

impl RowSums {
    /// Add the pair of particle `[x, z, u, w]` `i` and neighbour `j` with the record `nb`;
    /// returns its coefficient a_ij.
    #[inline(always)]
    fn add(
        &mut self,
        kc: f64,
        [xi, zi, ui, wi]: Predicted,
        [xj, zj, uj, wj]: Predicted,
        nb: &Nb,
    ) -> f64 {
        let (dx, dz) = (xi - xj, zi - zj);
        self.div += ((ui - uj) * dx + (wi - wj) * dz) * nb.grad_factor();
        let a = kc * nb.laplacian_factor();
        self.diag += a;
        self.mx -= a * dx;
        self.mz -= a * dz;
        a
    }
}

/// The PPE source of the converged step for a particle with kernel-summation density `rho_num`
/// and velocity divergence `div` (D6): the whole divergence, div u*/dt, plus the
/// density-invariance term of the summation density, in the interior and bounded by the drift
/// cap as in D7. `blend` is the term's weight per step, α (dt/τ)² with τ = [`DENSITY_TIME`], so
/// that the term itself, α (ρ0 − ρ*)/(ρ0 τ²), does not depend on dt.
///
/// With D7's α (ρ0 − ρ*)/(ρ0 dt²) at a fixed α, the term restores a density error at a rate
/// α/dt: the smaller the step the stiffer the volume constraint, and the small-wave period grew
/// with 1/dt (h/L = 0.25, dp = 7 mm, 3 mm wave, α = 0.05: −0.79, +0.30, +0.86 % against eq. 2.24
/// at dt = 2, 1, 0.5 ms; −1.77 / −1.53 % at 2 / 1 ms without the term). With the dt-independent
/// term: −0.79, −1.04, −1.04 % (docs/investigations/v3-free-sloshing-frequency.md).
///
/// Unlike D7's blend, the divergence keeps its full weight: (1 − α) div u*/dt leaves a share α
/// of the divergence in every step, a compressibility that lengthened the small-wave period with
/// α (h/L = 0.25, dp = 7 mm, 3 mm wave: −1.14, −0.65, −0.20, +0.76 % against eq. 2.24 at α =
/// 0.01, 0.05, 0.1, 0.2). With the whole divergence, α restores the liquid's volume after
/// sloshing: at α = 0.01 the surface of T3 under a held tilt stood 0.1–0.27 mm high after the
/// ramp, at α = 0.05 within ±0.1 mm of the still level (docs/investigations).
#[inline(always)]
fn source(c: &Parameters, blend: f64, rho_num: f64, div: f64, inv_dt: f64, inv_dt2: f64) -> f64 {
    let (rho0, cap) = (c.rest_density, c.density_error_cap);
    let drho = if c.density == DensityOption::Summation && rho_num >= c.interior_density {
        ((rho0 - rho_num / c.lattice_sum) / rho0).clamp(-cap, cap)
    } else {
        0.0
    };
    div * inv_dt + blend * drho * inv_dt2
}

/// The PPE operator of step 4, matrix-free on the step's neighbour lists.
struct Ppe<'a> {
    ff: &'a List,
    fw: &'a List,
    wf: &'a List,
    /// A_ij = kc c_ij (the lists' Laplacian factor).
    kc: f64,
    diag: &'a [f64],
    inv: &'a [f64],
    fixed: &'a [bool],
    wsum: &'a [f64],
    pw_lin: &'a mut Vec<f64>,
}

impl Ppe<'_> {
    /// pw_lin = Σ_f W_wf x_f / Σ_f W_wf per wall (the Adami pressure without its body part).
    fn wall_pressures(&mut self, x: &[f64]) {
        let (wf, wsum) = (self.wf, self.wsum);
        let nw = self.pw_lin.len();
        self.pw_lin
            .par_iter_mut()
            .enumerate()
            .with_min_len(crate::blocks::min_len(nw))
            .for_each(|(k, pw)| {
                *pw = if wsum[k] > 0.0 {
                    // SAFETY: list indices are within the fluid arrays (`at`).
                    let s: f64 = wf
                        .of(k)
                        .iter()
                        .map(|nb| unsafe { at(x, nb.j as usize) } * nb.kernel())
                        .sum();
                    s / wsum[k]
                } else {
                    0.0
                };
            });
    }
}

impl Operator for Ppe<'_> {
    fn apply(&mut self, x: &[f64], y: &mut [f64]) {
        self.wall_pressures(x);
        let (ff, fw, kc) = (self.ff, self.fw, self.kc);
        let (diag, fixed, pw) = (self.diag, self.fixed, &*self.pw_lin);
        let n = y.len();
        y.par_iter_mut()
            .enumerate()
            .with_min_len(crate::blocks::min_len(n))
            .for_each(|(i, y)| {
                if fixed[i] {
                    *y = x[i];
                    return;
                }
                // SAFETY: list indices are within the fluid and wall arrays (`at`).
                let sf: f64 = ff
                    .of(i)
                    .iter()
                    .map(|nb| nb.laplacian_factor() * unsafe { at(x, nb.j as usize) })
                    .sum();
                let sw: f64 = fw
                    .of(i)
                    .iter()
                    .map(|nb| nb.laplacian_factor() * unsafe { at(pw, nb.j as usize) })
                    .sum();
                *y = diag[i] * x[i] - kc * (sf + sw);
            });
    }

    fn inv_diag(&self) -> &[f64] {
        self.inv
    }
}
