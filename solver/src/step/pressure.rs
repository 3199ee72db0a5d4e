//! The explicit pressure update: one fused pass over the fluid at x* giving the free-surface
//! density (docs/model.md#d9-free-surface), the divergence of u* and the intermediate density
//! (docs/model.md#d6-intermediate-density), the blended source
//! (docs/model.md#d7-pressure-poisson-equation) and one explicit Jacobi update of the PPE
//! (docs/model.md#d8-explicit-pressure-update). The pass also sums the kernel-summation density
//! of the interior for the volume hold (docs/model.md#volume-hold-of-the-explicit-scheme),
//! over fixed chunks combined in chunk order (the same bits for any thread count).

use crate::blocks;
use crate::fluid::{Predicted, WallParticles};
use crate::neighbours::{at, one_at_a_time, Fused, HalfSums, List, PairTerm};
use crate::params::Parameters;
use rayon::prelude::*;

/// P^{n+1} of every fluid particle into `pressure_next` from the predicted state and the walls
/// of the step and the fluid–fluid sums `ff` of the last pass of [`PressurePairs`] (P^n),
/// visiting (and so filling) the fluid–wall list `fw`. Returns the interior of the liquid at x* for the volume hold (None
/// when no particle is interior), its chunk sums collected in `parts` (a buffer reused from step
/// to step).
#[allow(clippy::too_many_arguments)]
pub(crate) fn explicit_update(
    p: &Parameters,
    dt: f64,
    predicted: &[Predicted],
    walls: &WallParticles,
    ff: HalfSums<'_, 4>,
    fw: &Fused<'_>,
    pressure_next: &mut [f64],
    parts: &mut Vec<InteriorSums>,
) -> Option<Interior> {
    let (wx, wz, wu, ww, wp) = (&walls.x, &walls.z, &walls.u, &walls.w, &walls.pressure);
    let (m, rho0) = (p.particle_mass, p.rest_density);
    let w0 = p.kernel.w(0.0);
    let kc = pair_weight(p);
    let inv_dt = 1.0 / dt;
    let inv_dt2 = inv_dt * inv_dt;
    let nchunks = pressure_next.len().div_ceil(blocks::CHUNK);
    pressure_next
        .par_chunks_mut(blocks::CHUNK)
        .enumerate()
        .with_min_len(blocks::min_len(nchunks))
        .map(|(k, chunk)| {
            let (mut interior_sum, mut interior, mut lowest) = (0.0, 0, f64::INFINITY);
            for (i, pn) in (k * blocks::CHUNK..).zip(chunk.iter_mut()) {
                let [xi, zi, ui, wi] = predicted[i];
                let [sw, mut sdiv, mut sc, mut scp] = ff.of(i);
                let mut sw = w0 + sw;
                // SAFETY: each particle is visited once, by the thread of its block; list indices
                // are within the wall arrays (`at`).
                unsafe {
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
                if p.is_interior(rho_num) {
                    interior_sum += rho_num;
                    interior += 1;
                    lowest = lowest.min(zi);
                }
                *pn = if rho_num < p.free_surface_density || sc <= 0.0 {
                    0.0
                } else {
                    ((scp - src) / sc).max(0.0)
                };
            }
            InteriorSums {
                density: interior_sum,
                count: interior,
                lowest,
            }
        })
        .collect_into_vec(parts);
    let (sum, count, lowest) = parts.iter().fold((0.0, 0, f64::INFINITY), |(s, c, l), q| {
        (s + q.density, c + q.count, l.min(q.lowest))
    });
    (count > 0).then(|| Interior {
        density: sum / count as f64,
        lowest,
    })
}

/// The PPE's pair weight over the Laplacian factor: 8 m / (rho_i + rho_j)^2 with rho = rho0.
fn pair_weight(p: &Parameters) -> f64 {
    2.0 * p.particle_mass / (p.rest_density * p.rest_density)
}

/// The fluid–fluid sums of the pressure pass, per particle i: the kernel sum of W, of
/// (u_i - u_j) . grad_i W_ij, of the PPE pair weights kc c_ij and of kc c_ij P_j.
#[derive(Clone, Copy)]
pub(crate) struct PressurePairs<'a> {
    /// Predicted state [x*, z*, u*, w*] of the fluid.
    pub predicted: &'a [Predicted],
    /// P^n of the fluid (Pa).
    pub pressure: &'a [f64],
    /// The PPE's pair weight over the Laplacian factor, 8 m / (2 rho0)^2 (m3/kg).
    pub kc: f64,
}

impl<'a> PressurePairs<'a> {
    /// The sums of the pass at the state `predicted`, P^n `pressure`.
    pub fn new(p: &Parameters, predicted: &'a [Predicted], pressure: &'a [f64]) -> Self {
        PressurePairs {
            predicted,
            pressure,
            kc: pair_weight(p),
        }
    }
}

impl PairTerm<4> for PressurePairs<'_> {
    type Own = (Predicted, f64);
    #[inline(always)]
    fn own(&self, i: usize) -> (Predicted, f64) {
        (self.predicted[i], self.pressure[i])
    }
    #[inline(always)]
    fn pair(
        &self,
        &([xi, zi, ui, wi], pi): &(Predicted, f64),
        j: usize,
        w: f64,
        grad: f64,
        lap: f64,
    ) -> ([f64; 4], [f64; 4]) {
        // SAFETY: pair indices are within the fluid arrays (`at`).
        let ([xj, zj, uj, wj], pj) = unsafe { (at(self.predicted, j), at(self.pressure, j)) };
        // symmetric: x_ij and u_ij both change sign for the partner
        let div = ((ui - uj) * (xi - xj) + (wi - wj) * (zi - zj)) * grad;
        let cij = self.kc * lap;
        ([w, div, cij, cij * pj], [w, div, cij, cij * pi])
    }
    const GROUPED: bool = true;
    #[inline(always)]
    fn pair4<const AVX: bool>(
        &self,
        own: &(Predicted, f64),
        j: [usize; 4],
        rec: &[[f32; 4]; 4],
    ) -> [([f64; 4], [f64; 4]); 4] {
        #[cfg(target_arch = "x86_64")]
        if AVX {
            // SAFETY: AVX: the caller is compiled for AVX; pair indices are within the
            // fluid arrays (`at`).
            return unsafe { pressure4_avx(self, own, j, rec) };
        }
        one_at_a_time(self, own, j, rec)
    }
}

/// [`PressurePairs::pair`] of four pairs, lane by lane in AVX registers: the same operations
/// in the same order (no FMA), so the same bits.
///
/// # Safety
/// The CPU has AVX; every j is within the fluid arrays.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
unsafe fn pressure4_avx(
    t: &PressurePairs,
    &([xi, zi, ui, wi], pi): &(Predicted, f64),
    j: [usize; 4],
    rec: &[[f32; 4]; 4],
) -> [([f64; 4], [f64; 4]); 4] {
    use std::arch::x86_64::*;
    // SAFETY: the caller's contract (j within the arrays; `rec` is 16-byte aligned records,
    // read unaligned anyway).
    unsafe {
        let state = |q: usize| _mm256_loadu_pd(t.predicted.as_ptr().add(j[q]).cast::<f64>());
        let (s0, s1, s2, s3) = (state(0), state(1), state(2), state(3));
        // [x, z, u, w] of four partners to x, z, u, w of the four
        let (a, b) = (_mm256_unpacklo_pd(s0, s1), _mm256_unpackhi_pd(s0, s1));
        let (c, d) = (_mm256_unpacklo_pd(s2, s3), _mm256_unpackhi_pd(s2, s3));
        let xj = _mm256_permute2f128_pd(a, c, 0x20);
        let uj = _mm256_permute2f128_pd(a, c, 0x31);
        let zj = _mm256_permute2f128_pd(b, d, 0x20);
        let wj = _mm256_permute2f128_pd(b, d, 0x31);
        // the records [W, grad, lap, inside] to W, grad and lap of the four
        let r = |q: usize| _mm_loadu_ps(rec[q].as_ptr());
        let (r0, r1, r2, r3) = (r(0), r(1), r(2), r(3));
        let (lo01, hi01) = (_mm_unpacklo_ps(r0, r1), _mm_unpackhi_ps(r0, r1));
        let (lo23, hi23) = (_mm_unpacklo_ps(r2, r3), _mm_unpackhi_ps(r2, r3));
        let w = _mm256_cvtps_pd(_mm_movelh_ps(lo01, lo23));
        let grad = _mm256_cvtps_pd(_mm_movehl_ps(lo23, lo01));
        let lap = _mm256_cvtps_pd(_mm_movelh_ps(hi01, hi23));
        let p = |q: usize| *t.pressure.get_unchecked(j[q]);
        let pj = _mm256_set_pd(p(3), p(2), p(1), p(0));
        let set = _mm256_set1_pd;
        let div = _mm256_mul_pd(
            _mm256_add_pd(
                _mm256_mul_pd(_mm256_sub_pd(set(ui), uj), _mm256_sub_pd(set(xi), xj)),
                _mm256_mul_pd(_mm256_sub_pd(set(wi), wj), _mm256_sub_pd(set(zi), zj)),
            ),
            grad,
        );
        let cij = _mm256_mul_pd(set(t.kc), lap);
        let cpj = _mm256_mul_pd(cij, pj);
        let cpi = _mm256_mul_pd(cij, set(pi));
        // back to one vector per pair: [W, div, cij, cij P_j] and [W, div, cij, cij P_i]
        let (a, b) = (_mm256_unpacklo_pd(w, div), _mm256_unpackhi_pd(w, div));
        let (c, d) = (_mm256_unpacklo_pd(cij, cpj), _mm256_unpackhi_pd(cij, cpj));
        let (e, g) = (_mm256_unpacklo_pd(cij, cpi), _mm256_unpackhi_pd(cij, cpi));
        // the low 128-bit halves of two vectors (pairs 0, 1) or their high halves (pairs 2, 3)
        let v = |m: __m256d| std::mem::transmute::<__m256d, [f64; 4]>(m);
        let low = |x, y| v(_mm256_permute2f128_pd(x, y, 0x20));
        let high = |x, y| v(_mm256_permute2f128_pd(x, y, 0x31));
        [
            (low(a, c), low(a, e)),
            (low(b, d), low(b, g)),
            (high(a, c), high(a, e)),
            (high(b, d), high(b, g)),
        ]
    }
}

/// The interior particles of one chunk of the pressure pass: summed in chunk order.
#[derive(Clone, Copy, Debug)]
pub(crate) struct InteriorSums {
    /// Sum of their kernel-summation densities (kg/m3).
    density: f64,
    /// How many.
    count: usize,
    /// Height of the lowest (m; infinite when none).
    lowest: f64,
}

/// The interior of the liquid (the particles of [`Parameters::is_interior`]) as the volume
/// hold reads it (docs/model.md#volume-hold-of-the-explicit-scheme).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Interior {
    /// Mean kernel-summation density of the interior particles (kg/m3).
    pub density: f64,
    /// Height of the lowest interior particle (m): the anchor of the hold's stretch.
    pub lowest: f64,
}

/// Mean kernel-summation density of the interior particles (kg/m3, as returned by
/// [`explicit_update`]) from the filled fluid–fluid and fluid–wall lists `ff`, `fw` of `n` fluid
/// particles; None when no particle is interior.
pub(crate) fn interior_density_mean(p: &Parameters, ff: &List, fw: &List, n: usize) -> Option<f64> {
    let w0 = p.kernel.w(0.0);
    let (mut sum, mut count) = (0.0, 0);
    for i in 0..n {
        let sw = ff
            .of(i)
            .iter()
            .chain(fw.of(i))
            .fold(w0, |s, nb| s + nb.kernel());
        let rho_num = p.particle_mass * sw;
        if p.is_interior(rho_num) {
            sum += rho_num;
            count += 1;
        }
    }
    (count > 0).then(|| sum / count as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pressure pass's four-pair form gives each pair the bits of the pair-by-pair form,
    /// in AVX registers (where the CPU has AVX) and without, for pairs with records inside and
    /// beyond the support (exact zeros) and partners in any order.
    #[test]
    fn four_pairs_at_once_are_the_bits_of_one_at_a_time() {
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let n = 64;
        let predicted: Vec<Predicted> = (0..n)
            .map(|_| [rnd(), rnd(), 0.3 * rnd(), 0.3 * rnd()])
            .collect();
        let pressure: Vec<f64> = (0..n).map(|_| 3e3 * (rnd() + 0.6)).collect();
        let t = PressurePairs {
            predicted: &predicted,
            pressure: &pressure,
            kc: 2e-9,
        };
        let bits = |r: &[([f64; 4], [f64; 4]); 4]| {
            r.map(|(a, b)| (a.map(f64::to_bits), b.map(f64::to_bits)))
        };
        for case in 0..500 {
            let i = case % n;
            let own = t.own(i);
            let j: [usize; 4] = std::array::from_fn(|_| ((rnd() + 0.5) * n as f64) as usize % n);
            let rec: [[f32; 4]; 4] = std::array::from_fn(|q| {
                if (case + q) % 5 == 0 {
                    [0.0; 4]
                } else {
                    [
                        (50.0 * (rnd() + 0.5)) as f32,
                        (-4e4 * (rnd() + 0.5)) as f32,
                        (-2e3 * (rnd() + 0.5)) as f32,
                        1.0,
                    ]
                }
            });
            let one = one_at_a_time(&t, &own, j, &rec);
            assert_eq!(bits(&t.pair4::<false>(&own, j, &rec)), bits(&one));
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx") {
                assert_eq!(
                    bits(&t.pair4::<true>(&own, j, &rec)),
                    bits(&one),
                    "case {case}"
                );
            }
        }
    }
}
