//! Wendland C2 kernel in 2-D (D1) and its gradient factor (D2).

use std::f64::consts::PI;

/// Wendland C2 kernel with smoothing length `h` (support 2h), 2-D normalisation (D1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wendland {
    /// Smoothing length h (m).
    pub h: f64,
    alpha: f64,
    inv_h: f64,
}

impl Wendland {
    /// Kernel of smoothing length `h`.
    pub fn new(h: f64) -> Self {
        Self {
            h,
            alpha: 7.0 / (4.0 * PI * h * h),
            inv_h: 1.0 / h,
        }
    }

    /// Support radius 2h.
    pub fn support(&self) -> f64 {
        2.0 * self.h
    }

    /// W(r) = 7/(4 pi h^2) (1 - q/2)^4 (2q + 1), q = r/h < 2 (D1).
    #[inline]
    pub fn w(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q >= 2.0 {
            return 0.0;
        }
        let t = 1.0 - 0.5 * q;
        let t2 = t * t;
        self.alpha * t2 * t2 * (2.0 * q + 1.0)
    }

    /// [`Wendland::w`] written branch-free (the same bits), so that loops over many pairs
    /// vectorise.
    #[inline(always)]
    pub fn w_select(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        let t = 1.0 - 0.5 * q;
        let t2 = t * t;
        let w = self.alpha * t2 * t2 * (2.0 * q + 1.0);
        if q >= 2.0 {
            0.0
        } else {
            w
        }
    }

    /// (1/r) dW/dr = -5 alpha (1 - q/2)^3 / h^2, so that grad_i W_ij = x_ij * f (D2).
    #[inline]
    pub fn grad_factor(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q >= 2.0 {
            return 0.0;
        }
        let t = 1.0 - 0.5 * q;
        -5.0 * self.alpha * t * t * t * self.inv_h * self.inv_h
    }

    /// W and (1/r) dW/dr together, sharing the polynomial (hot path); branch-free, exactly
    /// zero beyond the support (q clamped to 2), so sums may include pairs outside it.
    #[inline]
    pub fn w_and_grad(&self, r: f64) -> (f64, f64) {
        let q = (r * self.inv_h).min(2.0);
        let t = 1.0 - 0.5 * q;
        let t3 = t * t * t;
        (
            self.alpha * t3 * t * (2.0 * q + 1.0),
            -5.0 * self.alpha * t3 * self.inv_h * self.inv_h,
        )
    }

    /// Sum of W over a full square lattice of spacing `dp` (self term included), times dp^2:
    /// the kernel-summation density of an interior particle over rho0 (1.00665 at h = 1.4 dp).
    pub fn lattice_sum(&self, dp: f64) -> f64 {
        let n = (2.0 * self.h / dp).ceil() as i64 + 1;
        let mut s = 0.0;
        for i in -n..=n {
            for j in -n..=n {
                let r = ((i * i + j * j) as f64).sqrt() * dp;
                s += self.w(r);
            }
        }
        s * dp * dp
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalised_and_lattice_sum() {
        let k = Wendland::new(1.4);
        // integral of W over the plane = 1 (radial quadrature)
        let n = 20000;
        let dr = 2.8 / n as f64;
        let s: f64 = (0..n)
            .map(|i| (i as f64 + 0.5) * dr)
            .map(|r| 2.0 * PI * r * k.w(r) * dr)
            .sum();
        assert!((s - 1.0).abs() < 1e-6, "{s}");
        let ls = Wendland::new(1.4 * 0.01).lattice_sum(0.01);
        assert!((ls - 1.00665).abs() < 5e-5, "{ls}");
    }

    #[test]
    fn gradient_matches_finite_difference() {
        let k = Wendland::new(0.5);
        for &r in &[0.05, 0.3, 0.7, 0.99] {
            let fd = (k.w(r + 1e-7) - k.w(r - 1e-7)) / 2e-7;
            let (w, g) = k.w_and_grad(r);
            assert!((w - k.w(r)).abs() < 1e-12);
            assert_eq!(k.w_and_grad(1.0 + 1e-12 + r), (0.0, -0.0));
            assert_eq!(k.w(r).to_bits(), k.w_select(r).to_bits());
            assert!(
                (g * r - fd).abs() < 1e-5 * fd.abs().max(1.0),
                "{r}: {} vs {fd}",
                g * r
            );
        }
    }
}
