//! Fourth-order Runge–Kutta–Gill integrator (thesis §3.3, §5.3, §6.2.3: "the structural response is
//! integrated in time using the 4th order Runge–Kutta–Gill method").

use std::f64::consts::FRAC_1_SQRT_2;

/// One Runge–Kutta–Gill step of `y' = f(t, y)` from `t` to `t + h` for an `N`-dimensional state.
///
/// Gill's coefficients (1951): `k1 = h f(t, y)`, `y1 = y + k1/2`; `k2 = h f(t + h/2, y1)`,
/// `y2 = y + (√2−1)/2 k1 + (1 − 1/√2) k2`; `k3 = h f(t + h/2, y2)`, `y3 = y − k2/√2 + (1 + 1/√2) k3`;
/// `k4 = h f(t + h, y3)`; `y(t+h) = y + k1/6 + (1 − 1/√2) k2/3 + (1 + 1/√2) k3/3 + k4/6`.
/// Fourth-order accurate (tested in `tests/structure.rs`).
pub fn rk_gill_step<const N: usize, F>(mut f: F, t: f64, y: &[f64; N], h: f64) -> [f64; N]
where
    F: FnMut(f64, &[f64; N]) -> [f64; N],
{
    let a = 1.0 - FRAC_1_SQRT_2;
    let b = 1.0 + FRAC_1_SQRT_2;
    let k1 = scale(&f(t, y), h);
    let y1 = axpy(y, &[(0.5, &k1)]);
    let k2 = scale(&f(t + 0.5 * h, &y1), h);
    let y2 = axpy(y, &[(-0.5 + FRAC_1_SQRT_2, &k1), (a, &k2)]);
    let k3 = scale(&f(t + 0.5 * h, &y2), h);
    let y3 = axpy(y, &[(-FRAC_1_SQRT_2, &k2), (b, &k3)]);
    let k4 = scale(&f(t + h, &y3), h);
    axpy(
        y,
        &[
            (1.0 / 6.0, &k1),
            (a / 3.0, &k2),
            (b / 3.0, &k3),
            (1.0 / 6.0, &k4),
        ],
    )
}

fn scale<const N: usize>(v: &[f64; N], h: f64) -> [f64; N] {
    let mut o = *v;
    o.iter_mut().for_each(|x| *x *= h);
    o
}

fn axpy<const N: usize>(y: &[f64; N], terms: &[(f64, &[f64; N])]) -> [f64; N] {
    let mut o = *y;
    for (c, k) in terms {
        for i in 0..N {
            o[i] += c * k[i];
        }
    }
    o
}
