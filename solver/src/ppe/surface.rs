//! Where the real free surface is, seen from a particle: its distance s from the kernel-sum
//! ratio, for the Dirichlet condition P = 0 at the surface (not at the surface particles).
//!
//! The real surface of a particle layer lies half a spacing above the centres of its top row
//! (a row stands for a strip of width dp: the midpoint rule). A particle's kernel sum over its
//! neighbours (fluid and wall, itself included) relative to a full lattice's, `rhat`, falls with
//! the part of its support that lies beyond the surface. On the square lattice rhat takes known
//! values at the top row (s = dp/2), the second row (s = 3 dp/2), …; [`SurfaceTable`] maps rhat to
//! s piecewise linearly through those values, rhat = 1/2 at s = 0 (a particle on the surface
//! sees half a plane) and rhat = 1 at s = 2h (a full support).

use crate::kernel::Wendland;

/// Kernel-sum ratio above which a particle is treated as interior: no void correction. Its
/// support may still reach a little beyond the surface (the second row at h/dp = 1.2 sees 0.1 %
/// of void), but the Laplacian moment of a disordered interior arrangement fluctuates by more
/// than that void's.
pub(crate) const VOID_GATE: f64 = 0.995;

/// rhat → distance to the real surface, calibrated on the square lattice of spacing dp.
#[derive(Clone, Debug)]
pub(crate) struct SurfaceTable {
    /// (rhat, s) knots, rhat increasing.
    knots: Vec<(f64, f64)>,
    /// The gradient moment B = Σ_j V ∇_i W_ij ⊗ x_ji of a full lattice, b_full I (0.991 at
    /// h/dp = 1.4, 0.964 at 1.2: the lattice sum falls short of the integral's 1).
    pub b_full: f64,
}

impl SurfaceTable {
    /// The table of the kernel at lattice spacing dp.
    pub fn new(kernel: &Wendland, dp: f64) -> SurfaceTable {
        let full = kernel.lattice_sum(dp);
        let n = (kernel.support() / dp).ceil() as i64 + 1;
        let mut knots = vec![(0.5, 0.0)];
        for row in 0..=n {
            // a particle `row` rows below the top row: lattice rows j <= row above or level with it
            let mut sum = 0.0;
            for i in -n..=n {
                for j in -n..=row {
                    sum += kernel.w(((i * i + j * j) as f64).sqrt() * dp);
                }
            }
            let rhat = sum * dp * dp / full;
            let s = (row as f64 + 0.5) * dp;
            if rhat >= 1.0 - 1e-12 || s >= kernel.support() {
                break;
            }
            knots.push((rhat, s));
        }
        knots.push((1.0, kernel.support()));
        let mut b_full = 0.0;
        for i in -n..=n {
            for j in -n..=n {
                if i != 0 || j != 0 {
                    let x = i as f64 * dp;
                    b_full -= kernel.grad_factor(((i * i + j * j) as f64).sqrt() * dp) * x * x;
                }
            }
        }
        SurfaceTable {
            knots,
            b_full: b_full * dp * dp,
        }
    }

    /// Distance (m) from a particle with kernel-sum ratio `rhat` to the real surface: 0 at
    /// rhat <= 1/2, infinite at rhat >= 1.
    pub fn distance(&self, rhat: f64) -> f64 {
        let k = &self.knots;
        if rhat <= k[0].0 {
            return 0.0;
        }
        if rhat >= 1.0 {
            return f64::INFINITY;
        }
        let i = k.partition_point(|p| p.0 <= rhat).clamp(1, k.len() - 1);
        let (a, b) = (k[i - 1], k[i]);
        a.1 + (b.1 - a.1) * (rhat - a.0) / (b.0 - a.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lattice_rows_map_to_their_surface_distance() {
        let dp = 0.01;
        let t = SurfaceTable::new(&Wendland::new(1.4 * dp), dp);
        // h/dp = 1.4: top row 0.7655, second row 0.9888 (the third row has a full support)
        assert_eq!(t.knots.len(), 4, "{:?}", t.knots);
        assert!((t.knots[1].0 - 0.7655).abs() < 1e-4, "{:?}", t.knots);
        assert!((t.knots[2].0 - 0.9888).abs() < 1e-4, "{:?}", t.knots);
        assert!((t.distance(t.knots[1].0) - 0.5 * dp).abs() < 1e-12);
        assert!((t.distance(t.knots[2].0) - 1.5 * dp).abs() < 1e-12);
        assert_eq!(t.distance(0.4), 0.0);
        assert_eq!(t.distance(1.0), f64::INFINITY);
        assert!(t.distance(0.9) > 0.5 * dp && t.distance(0.9) < 1.5 * dp);
        assert!((t.b_full - 0.991).abs() < 1e-3, "{}", t.b_full);
    }
}
