//! Preconditioned BiCGSTAB (van der Vorst 1992) for the pressure Poisson equation, with dot
//! products summed in fixed chunks of [`CHUNK`] entries combined in chunk order, so that the
//! iterates — and the iteration count — are the same bits for any thread count.

use crate::memory::{self, OutOfMemory};
use rayon::prelude::*;

/// Entries per partial sum of a dot product (fixed: the sums do not depend on the thread count).
pub(crate) const CHUNK: usize = 256;

/// A linear operator y = A x with a diagonal (Jacobi) preconditioner.
pub(crate) trait Operator: Sync {
    /// y = A x.
    fn apply(&mut self, x: &[f64], y: &mut [f64]);
    /// 1 / (the preconditioner's diagonal) of row i.
    fn inv_diag(&self) -> &[f64];
}

/// Work vectors of the solver (sized once).
#[derive(Default)]
pub(crate) struct Krylov {
    r: Vec<f64>,
    r0: Vec<f64>,
    p: Vec<f64>,
    v: Vec<f64>,
    s: Vec<f64>,
    t: Vec<f64>,
    ph: Vec<f64>,
    sh: Vec<f64>,
    partial: Vec<f64>,
}

/// How a solve ended.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Outcome {
    /// Iterations taken (0: the warm start already met the tolerance).
    pub iterations: usize,
    /// Final residual over the right-hand side, ||b - A x|| / ||b||.
    pub residual: f64,
    /// Whether the tolerance was met.
    pub converged: bool,
}

/// Sum of f(a_k, b_k) over all k, in fixed chunks combined in chunk order.
fn reduce2(
    partial: &mut Vec<f64>,
    a: &[f64],
    b: &[f64],
    f: impl Fn(f64, f64) -> f64 + Sync,
) -> f64 {
    let nch = a.len().div_ceil(CHUNK);
    partial.resize(nch, 0.0);
    partial
        .par_iter_mut()
        .zip(a.par_chunks(CHUNK).zip(b.par_chunks(CHUNK)))
        .with_min_len(crate::blocks::min_len(nch))
        .for_each(|(s, (a, b))| *s = a.iter().zip(b).map(|(&x, &y)| f(x, y)).sum());
    partial.iter().sum()
}

fn dot(partial: &mut Vec<f64>, a: &[f64], b: &[f64]) -> f64 {
    reduce2(partial, a, b, |x, y| x * y)
}

impl Krylov {
    /// Work vectors for systems of `n` unknowns, allocated fallibly.
    pub fn new(n: usize) -> Result<Self, OutOfMemory> {
        const WHAT: &str = "the pressure solver's work vectors";
        let mut k = Krylov::default();
        for v in k.vectors() {
            memory::resize(v, n, 0.0, WHAT)?;
        }
        memory::resize(&mut k.partial, n.div_ceil(CHUNK), 0.0, WHAT)?;
        Ok(k)
    }

    fn vectors(&mut self) -> [&mut Vec<f64>; 8] {
        [
            &mut self.r,
            &mut self.r0,
            &mut self.p,
            &mut self.v,
            &mut self.s,
            &mut self.t,
            &mut self.ph,
            &mut self.sh,
        ]
    }

    fn size(&mut self, n: usize) {
        for v in self.vectors() {
            v.resize(n, 0.0);
        }
    }

    /// Solve A x = b from the initial guess in `x` until ||b - A x|| <= tol ||b|| or `max_it`
    /// iterations (right-preconditioned BiCGSTAB; a breakdown restarts from the current residual).
    pub fn solve(
        &mut self,
        op: &mut impl Operator,
        b: &[f64],
        x: &mut [f64],
        tol: f64,
        max_it: usize,
    ) -> Outcome {
        let n = b.len();
        self.size(n);
        let len = crate::blocks::min_len(n);
        let bnorm = dot(&mut self.partial, b, b).sqrt();
        if bnorm == 0.0 {
            x.fill(0.0);
            return Outcome {
                iterations: 0,
                residual: 0.0,
                converged: true,
            };
        }
        let target = tol * bnorm;
        op.apply(x, &mut self.r);
        self.r
            .par_iter_mut()
            .zip(b.par_iter())
            .with_min_len(len)
            .for_each(|(r, &b)| *r = b - *r);
        let mut rnorm = dot(&mut self.partial, &self.r, &self.r).sqrt();
        let mut out = Outcome {
            iterations: 0,
            residual: rnorm / bnorm,
            converged: rnorm <= target,
        };
        if out.converged {
            return out;
        }
        self.r0.copy_from_slice(&self.r);
        self.p.fill(0.0);
        self.v.fill(0.0);
        let (mut rho, mut alpha, mut omega) = (1.0, 1.0, 1.0);
        while out.iterations < max_it {
            out.iterations += 1;
            let rho_new = dot(&mut self.partial, &self.r0, &self.r);
            if rho_new == 0.0 || omega == 0.0 || !rho_new.is_finite() {
                // breakdown: restart the Krylov space from the current residual
                self.r0.copy_from_slice(&self.r);
                self.p.fill(0.0);
                self.v.fill(0.0);
                (rho, alpha, omega) = (1.0, 1.0, 1.0);
                continue;
            }
            let beta = (rho_new / rho) * (alpha / omega);
            rho = rho_new;
            let inv = op.inv_diag();
            self.p
                .par_iter_mut()
                .zip(self.ph.par_iter_mut())
                .zip(self.r.par_iter().zip(self.v.par_iter()))
                .zip(inv.par_iter())
                .with_min_len(len)
                .for_each(|(((p, ph), (&r, &v)), &d)| {
                    *p = r + beta * (*p - omega * v);
                    *ph = d * *p;
                });
            op.apply(&self.ph, &mut self.v);
            let r0v = dot(&mut self.partial, &self.r0, &self.v);
            if r0v == 0.0 || !r0v.is_finite() {
                self.r0.copy_from_slice(&self.r);
                self.p.fill(0.0);
                self.v.fill(0.0);
                (rho, alpha, omega) = (1.0, 1.0, 1.0);
                continue;
            }
            alpha = rho / r0v;
            let inv = op.inv_diag();
            self.s
                .par_iter_mut()
                .zip(self.sh.par_iter_mut())
                .zip(self.r.par_iter().zip(self.v.par_iter()))
                .zip(inv.par_iter())
                .with_min_len(len)
                .for_each(|(((s, sh), (&r, &v)), &d)| {
                    *s = r - alpha * v;
                    *sh = d * *s;
                });
            let snorm = dot(&mut self.partial, &self.s, &self.s).sqrt();
            if snorm <= target {
                x.par_iter_mut()
                    .zip(self.ph.par_iter())
                    .with_min_len(len)
                    .for_each(|(x, &ph)| *x += alpha * ph);
                out.residual = snorm / bnorm;
                out.converged = true;
                return out;
            }
            op.apply(&self.sh, &mut self.t);
            let tt = dot(&mut self.partial, &self.t, &self.t);
            let ts = dot(&mut self.partial, &self.t, &self.s);
            omega = if tt > 0.0 { ts / tt } else { 0.0 };
            x.par_iter_mut()
                .zip(self.ph.par_iter().zip(self.sh.par_iter()))
                .zip(self.r.par_iter_mut())
                .zip(self.s.par_iter().zip(self.t.par_iter()))
                .with_min_len(len)
                .for_each(|(((x, (&ph, &sh)), r), (&s, &t))| {
                    *x += alpha * ph + omega * sh;
                    *r = s - omega * t;
                });
            rnorm = dot(&mut self.partial, &self.r, &self.r).sqrt();
            out.residual = rnorm / bnorm;
            if !rnorm.is_finite() {
                return out;
            }
            if rnorm <= target {
                out.converged = true;
                return out;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 1-D Poisson matrix with a nonsymmetric perturbation: tridiag(-1 - e, 2 + d, -1 + e).
    struct Tri {
        n: usize,
        inv: Vec<f64>,
    }

    impl Operator for Tri {
        fn apply(&mut self, x: &[f64], y: &mut [f64]) {
            for i in 0..self.n {
                let l = if i > 0 { x[i - 1] } else { 0.0 };
                let r = if i + 1 < self.n { x[i + 1] } else { 0.0 };
                y[i] = 2.1 * x[i] - 1.2 * l - 0.8 * r;
            }
        }
        fn inv_diag(&self) -> &[f64] {
            &self.inv
        }
    }

    #[test]
    fn bicgstab_solves_a_nonsymmetric_system_to_the_tolerance() {
        let n = 1000;
        let mut op = Tri {
            n,
            inv: vec![1.0 / 2.1; n],
        };
        let exact: Vec<f64> = (0..n).map(|i| (i as f64 * 0.01).sin()).collect();
        let mut b = vec![0.0; n];
        op.apply(&exact, &mut b);
        let mut x = vec![0.0; n];
        let out = Krylov::default().solve(&mut op, &b, &mut x, 1e-10, 2000);
        assert!(out.converged, "{out:?}");
        let err = x
            .iter()
            .zip(&exact)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-7, "max error {err} after {out:?}");
        // warm start at the solution: no iteration
        let again = Krylov::default().solve(&mut op, &b, &mut x, 1e-6, 10);
        assert_eq!(again.iterations, 0);
    }
}
