//! The converged pressure step (scene `numerics.pressure = "converged"`): the PPE solved to a
//! tolerance every step, with the free-surface condition P = 0 placed at the real surface, a
//! pressure gradient that sees the void beyond it, and particle shifting.
//!
//! Replaces steps 5–7 of the explicit step (D8 single Jacobi update, D9 P = 0 on the surface
//! particles, D3 symmetric gradient); prediction (D5), walls (D11 velocities), screens and the
//! position update are shared. Per step:
//!
//! 1. **Assembly** (one pass over the fluid at x*, filling the step's neighbour lists): the D7
//!    source from div u* (D6), the D4/D8 Laplacian coefficients A_ij, the kernel-sum ratio rhat
//!    (fluid + wall), the Laplacian moment M_i = Σ_j A_ij x_ji and the gradient moment
//!    B_i = Σ_j V_j ∇_i W_ij ⊗ x_ji.
//! 2. **Free surface** ([`surface`]): s_i, the distance to the real surface (dp/2 above the top
//!    row), from rhat. The void beyond the support is filled with ghosts carrying the linear
//!    extrapolation that vanishes at the surface, P_g = P_i (1 − n·x_ji / s_i), n = −M_i/|M_i|;
//!    their part of the Laplacian row is D_i P_i with D_i = |M_i| / s_i (the void's moment is −M_i:
//!    a full lattice's vanishes). Exact for the hydrostatic field on the lattice.
//! 3. **Solve** ([`krylov`]): Σ_f A_if (P_i − P_f) + Σ_w A_iw (P_i − P_w) + D_i P_i = −src_i with
//!    the Adami wall pressure P_w = Σ_f E_wf P_f + β_w (D11, linear in P, not clipped), by
//!    Jacobi-preconditioned BiCGSTAB warm-started from P^n, to ||r|| <= tol ||b||.
//! 4. **Correction**: u = u* − dt (∇P)_i/ρ0 with the difference gradient completed by the same
//!    ghosts, (∇P)_i = Σ_j V_j (P_j − P_i) ∇_i W_ij + (I − B_i) G_i, G_i = −(P_i/s_i) n_i — exact
//!    for a linear field on the truncated support, the difference form in the interior.
//! 5. **Shifting** (after the position update, [`shifting`]).

mod krylov;
mod shifting;
mod surface;

use crate::kernel::Wendland;
use crate::neighbours::{at, List, Neighbours};
use crate::scene::ConvergedOptions;
use crate::solver::Config;
use krylov::{Krylov, Operator, Outcome};
use rayon::prelude::*;
use surface::{SurfaceTable, VOID_GATE};

/// Void geometry of one fluid particle (step 2), zero for an interior particle.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Void {
    /// Outward unit normal n_i.
    pub n: [f64; 2],
    /// 1 / s_i (0 in the interior: no void correction).
    pub inv_s: f64,
    /// B_i = Σ_j V_j ∇_i W_ij ⊗ x_ji (symmetric: xx, xz, zz).
    pub b: [f64; 3],
    /// L_i = b_full B_i^-1 where the support reaches the void (I in the interior): the
    /// correction of the void-aware divergence and of its adjoint gradient (xx, xz, zz).
    pub l: [f64; 3],
}

/// Solver statistics of the converged step.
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
    diag: Vec<f64>,
    inv_diag: Vec<f64>,
    fixed: Vec<bool>,
    rhs: Vec<f64>,
    void: Vec<Void>,
    /// Adami wall pressure without its body-force part, per wall (operator scratch).
    pw_lin: Vec<f64>,
    krylov: Krylov,
    pub stats: PpeStats,
    dev: Dev,
}

/// Development variants (temporary).
#[derive(Clone, Copy, Debug, Default)]
struct Dev {
    grad: u8,
    surf: u8,
    clip: bool,
    div: bool,
    lam: f64,
    shift_h2: f64,
    wb: bool,
    wb_lo: f64,
    wb_w: f64,
    wb_scale: f64,
    preg: f64,
}

fn dev_from_env() -> Dev {
    let v = std::env::var("TLD_PPE").unwrap_or_default();
    let mut d = Dev::default();
    for t in v.split(',') {
        match t {
            "sym" => d.grad = 1,
            "symvoid" => d.grad = 2,
            "diffnovoid" => d.grad = 3,
            "renorm" => d.grad = 4,
            "particles" => d.surf = 1,
            "clip" => d.clip = true,
            "div" => d.div = true,
            "bvar" => d.grad = 5,
            "wb" => d.wb = true,
            t if t.starts_with("preg=") => d.preg = t[5..].parse().unwrap(),
            t if t.starts_with("wbs=") => d.wb_scale = t[4..].parse().unwrap(),
            "wbi" => {
                d.wb = true;
                d.wb_lo = 0.98;
                d.wb_w = 0.015;
            }
            "wbg" => {
                d.wb = true;
                d.wb_lo = 0.994;
                d.wb_w = 0.001;
            }
            "csym" => {
                d.grad = 7;
                d.div = true;
            }
            t if t.starts_with("h2=") => d.shift_h2 = t[3..].parse().unwrap(),
            t if t.starts_with("lam=") => {
                d.grad = 6;
                d.lam = t[4..].parse().unwrap();
            }
            _ => {}
        }
    }
    d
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
    pub cfg: &'a Config,
    pub dt: f64,
    /// [x*, z*, u*, w*] of the fluid particles.
    pub star: &'a mut [[f64; 4]],
    /// Body force per unit mass in the tank frame (D5), m/s2.
    pub b: [f64; 2],
    pub walls: Walls<'a>,
    /// Pressures: P^n in (warm start), P^{n+1} out; wall pressures out.
    pub p: &'a mut [f64],
    pub wp: &'a mut [f64],
    /// u* in, corrected velocities out; wall pair forces (D13) out.
    pub us: &'a mut [f64],
    pub ws: &'a mut [f64],
    pub fwx: &'a mut [f64],
    pub fwz: &'a mut [f64],
}

impl Converged {
    /// Stage for `nf` fluid and `nw` wall particles at spacing dp.
    pub fn new(opts: &ConvergedOptions, kernel: &Wendland, dp: f64, nf: usize, nw: usize) -> Self {
        Converged {
            opts: opts.clone(),
            table: SurfaceTable::new(kernel, dp),
            w_dp: kernel.w(dp),
            dp,
            diag: vec![0.0; nf],
            inv_diag: vec![0.0; nf],
            fixed: vec![false; nf],
            rhs: vec![0.0; nf],
            void: vec![Void::default(); nf],
            pw_lin: vec![0.0; nw],
            krylov: Krylov::default(),
            stats: PpeStats::default(),
            dev: dev_from_env(),
        }
    }

    /// Steps 1–4: assemble, solve, correct. Err when the solve does not reach its tolerance.
    pub fn pressure_step(&mut self, nl: &mut Neighbours, mut st: Step<'_>) -> Result<(), String> {
        self.balance(nl, &mut st);
        self.assemble(nl, &st);
        let Step {
            cfg: c,
            dt,
            star,
            walls,
            p,
            wp,
            us,
            ws,
            fwx,
            fwz,
            ..
        } = st;
        let star: &[[f64; 4]] = star;
        let mut op = Ppe {
            ff: &nl.ff,
            fw: &nl.fw,
            wf: &nl.wf,
            kc: 2.0 * c.m / (c.rho0 * c.rho0),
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
            if f || (self.dev.clip && *p < 0.0) {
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
        self.correct(nl, c, dt, star, &walls, p, wp, us, ws, fwx, fwz);
        Ok(())
    }

    /// Step 0 (first pass of the step, filling the ff and fw lists): the well-balanced body
    /// force. The body force b is replaced by the discrete gradient of the hydrostatic field
    /// P_h = ρ0 b·(x − x0) / b_full (x0 the centre of the still surface),
    /// b_d,i = Σ_j m (P_h,i + P_h,j)/ρ0² ∇_i W_ij: the same operator then acts on P and on
    /// gravity, so that only P − P_h (the dynamic pressure) drives the flow and the particle
    /// arrangement's operator errors do not scale with the hydrostatic pressure.
    fn balance(&mut self, nl: &mut Neighbours, st: &mut Step<'_>) {
        let c = st.cfg;
        let [ff, fw, _] = nl.fused();
        let (star, wl) = (&*st.star, &st.walls);
        let km = c.m / (c.rho0 * c.rho0);
        let full = c.rho0 * c.lattice_sum;
        let w0 = c.kernel.w(0.0);
        let [bx, bz] = st.b;
        let scale = c.rho0 / self.table.b_full;
        let (x0, z0) = (0.5 * c.length, c.depth);
        let preg = self.dev.preg * c.rho0 * (bx * bx + bz * bz).sqrt() * self.dp;
        let ph = |x: f64, z: f64| scale * (bx * (x - x0) + bz * (z - z0)) - preg;
        let on = self.dev.wb;
        let (wb_lo, wb_w) = (self.dev.wb_lo, self.dev.wb_w);
        let wb_scale = if self.dev.wb_scale > 0.0 {
            self.dev.wb_scale
        } else {
            1.0
        };
        let dt = st.dt;
        let n = star.len();
        st.us
            .par_iter_mut()
            .zip(st.ws.par_iter_mut())
            .enumerate()
            .with_min_len(crate::blocks::min_len(n))
            .for_each(|(i, (us, ws))| {
                let [xi, zi, _, _] = star[i];
                let phi = ph(xi, zi);
                let (mut gx, mut gz, mut sw) = (0.0, 0.0, w0);
                // SAFETY (both visits): each particle is visited once, by the thread of its block;
                // list indices are within the fluid and wall arrays (`at`).
                unsafe {
                    ff.visit(i, |j, w, f, _| {
                        let [xj, zj, _, _] = at(star, j);
                        let s = (phi + ph(xj, zj)) * f;
                        gx += s * (xi - xj);
                        gz += s * (zi - zj);
                        sw += w;
                    });
                    fw.visit(i, |j, w, f, _| {
                        let (xj, zj) = (at(wl.x, j), at(wl.z, j));
                        let s = (phi + ph(xj, zj)) * f;
                        gx += s * (xi - xj);
                        gz += s * (zi - zj);
                        sw += w;
                    });
                }
                if on {
                    let rhat = c.m * sw / full;
                    let chi = if wb_lo > 0.0 {
                        ((rhat - wb_lo) / wb_w).clamp(0.0, 1.0)
                    } else {
                        ((rhat - 0.5) / 0.2).clamp(0.0, 1.0)
                    };
                    let chi = chi * wb_scale;
                    *us += dt * chi * (km * gx - bx);
                    *ws += dt * chi * (km * gz - bz);
                }
            });
        if on {
            let (us, ws) = (&*st.us, &*st.ws);
            st.star
                .par_iter_mut()
                .enumerate()
                .with_min_len(crate::blocks::min_len(n))
                .for_each(|(i, s)| {
                    s[2] = us[i];
                    s[3] = ws[i];
                });
        }
    }

    /// Step 1–2: per-particle coefficients, source and void geometry (fills the ff and fw lists).
    fn assemble(&mut self, nl: &mut Neighbours, st: &Step<'_>) {
        let c = st.cfg;
        let (star, wl) = (&*st.star, &st.walls);
        let (ff, fw) = (&nl.ff, &nl.fw);
        let w0 = c.kernel.w(0.0);
        let kc = 2.0 * c.m / (c.rho0 * c.rho0);
        let vol = c.m / c.rho0;
        let dt = st.dt;
        let (inv_dt, inv_dt2) = (1.0 / dt, 1.0 / (dt * dt));
        let full = c.rho0 * c.lattice_sum;
        let table = &self.table;
        let dev = self.dev;
        let b_full = table.b_full;
        let n = star.len();
        self.diag
            .par_iter_mut()
            .zip(self.inv_diag.par_iter_mut())
            .zip(self.fixed.par_iter_mut())
            .zip(self.rhs.par_iter_mut().zip(self.void.par_iter_mut()))
            .enumerate()
            .with_min_len(crate::blocks::min_len(n))
            .for_each(|(i, (((diag, inv), fixed), (rhs, void)))| {
                let [xi, zi, ui, wi] = star[i];
                let (mut sw, mut sdiv, mut sa, mut swall) = (w0, 0.0, 0.0, 0.0);
                let (mut mx, mut mz) = (0.0, 0.0);
                let (mut bxx, mut bxz, mut bzz) = (0.0, 0.0, 0.0);
                // D = Σ_j V (u_j - u_i) ⊗ ∇_i W_ij
                let (mut dxx, mut dxz, mut dzx, mut dzz) = (0.0, 0.0, 0.0, 0.0);
                let mut pair = |dx: f64, dz: f64, w: f64, f: f64, lap: f64| {
                    sw += w;
                    let a = kc * lap;
                    sa += a;
                    mx -= a * dx;
                    mz -= a * dz;
                    bxx -= vol * f * dx * dx;
                    bxz -= vol * f * dx * dz;
                    bzz -= vol * f * dz * dz;
                    a
                };
                // SAFETY: list indices are within the fluid and wall arrays (`at`).
                unsafe {
                    for nb in ff.of(i) {
                        let (j, w, f, lap) = (nb.j as usize, nb.w(), nb.f(), nb.c());
                        let [xj, zj, uj, wj] = at(star, j);
                        let (dx, dz) = (xi - xj, zi - zj);
                        sdiv += ((ui - uj) * dx + (wi - wj) * dz) * f;
                        let (du, dw) = (vol * (uj - ui) * f, vol * (wj - wi) * f);
                        dxx += du * dx;
                        dxz += du * dz;
                        dzx += dw * dx;
                        dzz += dw * dz;
                        pair(dx, dz, w, f, lap);
                    }
                    for nb in fw.of(i) {
                        let (j, w, f, lap) = (nb.j as usize, nb.w(), nb.f(), nb.c());
                        let (dx, dz) = (xi - at(wl.x, j), zi - at(wl.z, j));
                        let (uj, wj) = (at(wl.u, j), at(wl.w, j));
                        sdiv += ((ui - uj) * dx + (wi - wj) * dz) * f;
                        let (du, dw) = (vol * (uj - ui) * f, vol * (wj - wi) * f);
                        dxx += du * dx;
                        dxz += du * dz;
                        dzx += dw * dx;
                        dzz += dw * dz;
                        let a = pair(dx, dz, w, f, lap);
                        let ws = at(wl.sum, j);
                        if ws > 0.0 {
                            swall += a * at(wl.body, j) / ws;
                        }
                    }
                }
                let rho_num = c.m * sw;
                let rhat = rho_num / full;
                let mut div = -c.m * sdiv / c.rho0;
                let det = bxx * bzz - bxz * bxz;
                let mut l = [1.0, 0.0, 1.0];
                if dev.div && rhat < VOID_GATE && det > 0.05 * b_full * b_full {
                    // void-aware divergence: tr(D B^-1) scaled to the interior's b_full
                    div = b_full * (dxx * bzz - dxz * bxz - dzx * bxz + dzz * bxx) / det;
                    l = [b_full * bzz / det, -b_full * bxz / det, b_full * bxx / det];
                }
                let src = c.ppe_source(rho_num, div, dt, inv_dt, inv_dt2);
                let s = table.distance(rhat);
                *fixed = if dev.surf == 1 {
                    rho_num < c.rho_fs || sa <= 0.0
                } else {
                    s <= 0.0 || sa <= 0.0
                };
                let mnorm = (mx * mx + mz * mz).sqrt();
                *void = Void {
                    b: [bxx, bxz, bzz],
                    l,
                    ..Void::default()
                };
                let mut d = 0.0;
                if dev.surf == 0 && rhat < VOID_GATE && mnorm > 0.0 && s > 0.0 {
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

    /// Step 4: velocity correction with the ghost-completed difference gradient; wall pair
    /// forces (D13, the symmetric pair form of the explicit scheme).
    #[allow(clippy::too_many_arguments)]
    fn correct(
        &self,
        nl: &Neighbours,
        c: &Config,
        dt: f64,
        star: &[[f64; 4]],
        wl: &Walls<'_>,
        p: &[f64],
        wp: &[f64],
        us: &mut [f64],
        ws: &mut [f64],
        fwx: &mut [f64],
        fwz: &mut [f64],
    ) {
        let (ff, fw) = (&nl.ff, &nl.fw);
        let km = c.m / (c.rho0 * c.rho0);
        let buffer = c.buffer_zone;
        let void = &self.void;
        let dev = self.dev;
        let b_full = self.table.b_full;
        let n = star.len();
        us.par_iter_mut()
            .zip(ws.par_iter_mut())
            .zip(fwx.par_iter_mut().zip(fwz.par_iter_mut()))
            .enumerate()
            .with_min_len(crate::blocks::min_len(n))
            .for_each(|(i, ((us, ws), (fwx, fwz)))| {
                let ([xi, zi, _, _], pi) = (star[i], p[i]);
                let v = void[i];
                let sym = match dev.grad {
                    1 | 5 | 6 => true,
                    2 => v.inv_s == 0.0,
                    _ => false,
                };
                let (mut gx, mut gz) = (0.0, 0.0);
                if dev.grad == 7 {
                    // corrected symmetric gradient Σ_j V (P_i L_i + P_j L_j) ∇W, the adjoint of
                    // the corrected divergence
                    let (mut sx, mut sz) = (0.0, 0.0);
                    for nb in ff.of(i) {
                        let j = nb.j as usize;
                        let ([xj, zj, _, _], pj, lj) =
                            unsafe { (at(star, j), at(p, j), at(void, j).l) };
                        let (dx, dz) = ((xi - xj) * nb.f(), (zi - zj) * nb.f());
                        sx += dx;
                        sz += dz;
                        gx += pj * (lj[0] * dx + lj[1] * dz);
                        gz += pj * (lj[1] * dx + lj[2] * dz);
                    }
                    let (mut hx, mut hz) = (0.0, 0.0);
                    for nb in fw.of(i) {
                        let j = nb.j as usize;
                        let (xj, zj, pj) = unsafe { (at(wl.x, j), at(wl.z, j), at(wp, j)) };
                        let (dx, dz) = ((xi - xj) * nb.f(), (zi - zj) * nb.f());
                        sx += dx;
                        sz += dz;
                        gx += pj * dx;
                        gz += pj * dz;
                        hx += (pi + pj) * dx;
                        hz += (pi + pj) * dz;
                    }
                    let li = v.l;
                    gx += pi * (li[0] * sx + li[1] * sz);
                    gz += pi * (li[1] * sx + li[2] * sz);
                    *us -= dt * km * gx;
                    *ws -= dt * km * gz;
                    *fwx = c.m * km * hx;
                    *fwz = c.m * km * hz;
                    return;
                }
                for nb in ff.of(i) {
                    let j = nb.j as usize;
                    // SAFETY: list indices are within the fluid arrays (`at`).
                    let ([xj, zj, _, _], pj) = unsafe { (at(star, j), at(p, j)) };
                    let s = if sym {
                        (pj + pi) * nb.f()
                    } else {
                        (pj - pi) * nb.f()
                    };
                    gx += s * (xi - xj);
                    gz += s * (zi - zj);
                }
                let (mut hx, mut hz) = (0.0, 0.0);
                for nb in fw.of(i) {
                    let j = nb.j as usize;
                    // SAFETY: list indices are within the wall arrays (`at`).
                    let (xj, zj, pj) = unsafe { (at(wl.x, j), at(wl.z, j), at(wp, j)) };
                    let (dx, dz) = (xi - xj, zi - zj);
                    if buffer && *us * dx + *ws * dz > 0.0 {
                        continue;
                    }
                    let s = if sym {
                        (pj + pi) * nb.f()
                    } else {
                        (pj - pi) * nb.f()
                    };
                    gx += s * dx;
                    gz += s * dz;
                    let sym = (pi + pj) * nb.f();
                    hx += sym * dx;
                    hz += sym * dz;
                }
                gx *= km;
                gz *= km;
                if (dev.grad == 5 || dev.grad == 6) && v.inv_s > 0.0 {
                    // S_i = Σ_real V ∇W (fluid + wall)
                    let (mut sx, mut sz) = (0.0, 0.0);
                    for nb in ff.of(i) {
                        let [xj, zj, _, _] = unsafe { at(star, nb.j as usize) };
                        sx += nb.f() * (xi - xj);
                        sz += nb.f() * (zi - zj);
                    }
                    for nb in fw.of(i) {
                        let j = nb.j as usize;
                        let (xj, zj) = unsafe { (at(wl.x, j), at(wl.z, j)) };
                        sx += nb.f() * (xi - xj);
                        sz += nb.f() * (zi - zj);
                    }
                    // 2 P_i S_i / rho0 (km = V / rho0 per unit f)
                    let (px, pz) = (2.0 * pi * km * sx, 2.0 * pi * km * sz);
                    if dev.grad == 5 {
                        gx -= 0.5 * px;
                        gz -= 0.5 * pz;
                    } else {
                        let g = -pi * v.inv_s / c.rho0;
                        let (gnx, gnz) = (g * v.n[0], g * v.n[1]);
                        let [bxx, bxz, bzz] = v.b;
                        let (vx, vz) =
                            (gnx - (bxx * gnx + bxz * gnz), gnz - (bxz * gnx + bzz * gnz));
                        gx += dev.lam * (vx - px);
                        gz += dev.lam * (vz - pz);
                    }
                }
                if dev.grad == 4 {
                    let [bxx, bxz, bzz] = v.b;
                    if v.inv_s > 0.0 {
                        // ghost completion, normalised by the full lattice's moment
                        let g = -pi * v.inv_s / c.rho0;
                        let (gnx, gnz) = (g * v.n[0], g * v.n[1]);
                        gx = (gx + b_full * gnx - (bxx * gnx + bxz * gnz)) / b_full;
                        gz = (gz + b_full * gnz - (bxz * gnx + bzz * gnz)) / b_full;
                    } else {
                        let det = bxx * bzz - bxz * bxz;
                        if det > 0.25 * b_full * b_full {
                            (gx, gz) = ((bzz * gx - bxz * gz) / det, (bxx * gz - bxz * gx) / det);
                        } else {
                            gx /= b_full;
                            gz /= b_full;
                        }
                    }
                } else if v.inv_s > 0.0 && !sym && dev.grad != 3 {
                    // the void's part (I - B) G of the ghost-completed gradient, G = -(P_i/s) n
                    let g = -pi * v.inv_s / c.rho0;
                    let (gnx, gnz) = (g * v.n[0], g * v.n[1]);
                    let [bxx, bxz, bzz] = v.b;
                    gx += gnx - (bxx * gnx + bxz * gnz);
                    gz += gnz - (bxz * gnx + bzz * gnz);
                }
                *us -= dt * gx;
                *ws -= dt * gz;
                *fwx = c.m * km * hx;
                *fwz = c.m * km * hz;
            });
    }

    pub(crate) fn dev_shift_h2_get(&self) -> f64 {
        self.dev.shift_h2
    }

    /// Step 5: particle shifting of the new positions (see [`shifting`]).
    pub fn shift(&self, nl: &Neighbours, s: shifting::Shift<'_>) {
        if self.opts.shifting > 0.0 || self.dev.shift_h2 > 0.0 {
            shifting::apply(self, nl, s);
        }
    }
}

pub(crate) use shifting::Shift;

/// The PPE operator of step 3, matrix-free on the step's neighbour lists.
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
                        .map(|nb| unsafe { at(x, nb.j as usize) } * nb.w())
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
                    .map(|nb| nb.c() * unsafe { at(x, nb.j as usize) })
                    .sum();
                let sw: f64 = fw
                    .of(i)
                    .iter()
                    .map(|nb| nb.c() * unsafe { at(pw, nb.j as usize) })
                    .sum();
                *y = diag[i] * x[i] - kc * (sf + sw);
            });
    }

    fn inv_diag(&self) -> &[f64] {
        self.inv
    }
}

impl Converged {
    /// Void geometry of the last assembly (for shifting's free-surface correction).
    pub(crate) fn voids(&self) -> &[Void] {
        &self.void
    }
}
