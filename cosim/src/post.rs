//! Post-processing (thesis §2.4, §3.4, §5.4, §6.4): RMS and peaks, Welch PSD, squared
//! mechanical admittance function (eq. 3.17), effective damping (eq. 5.11) with the bare-structure RMS
//! computed analytically from the force spectrum, energy dissipated per cycle (eq. 6.31–6.32),
//! steady-state per-cycle peak averaging for sweeps, normalised error between two curves (eq. 2.28).

use rustfft::{num_complex::Complex64, FftPlanner};
use std::f64::consts::PI;

/// Index of the first sample at or after `skip` seconds in a uniformly sampled signal with rate `fs`.
pub fn skip_index(fs: f64, skip: f64) -> usize {
    (skip * fs - 1e-9).ceil().max(0.0) as usize
}

/// Root-mean-square of `x` after skipping the first `skip` seconds (`fs` = sample rate, Hz).
/// The mean is *not* removed (thesis RMS of a zero-mean response).
pub fn rms(x: &[f64], fs: f64, skip: f64) -> f64 {
    let x = &x[skip_index(fs, skip).min(x.len())..];
    if x.is_empty() {
        return f64::NAN;
    }
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// Peak absolute value of `x` after skipping the first `skip` seconds.
pub fn peak(x: &[f64], fs: f64, skip: f64) -> f64 {
    x[skip_index(fs, skip).min(x.len())..]
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()))
}

/// Welch power spectral density (one-sided, density scaling, Hann window, constant detrend per
/// segment — the scipy.signal.welch defaults). Returns `(f, Pxx)` with `Pxx` in units²/Hz and
/// `∫ Pxx df ≈ variance`. `nperseg` samples per segment, `overlap` fraction (0.5 usual).
pub fn welch(x: &[f64], fs: f64, nperseg: usize, overlap: f64) -> (Vec<f64>, Vec<f64>) {
    let (f, p) = welch_cross(x, x, fs, nperseg, overlap);
    (f, p.into_iter().map(|c| c.re).collect())
}

/// Welch cross-spectral density `S_xy` (same conventions as [`welch`]).
pub fn welch_cross(
    x: &[f64],
    y: &[f64],
    fs: f64,
    nperseg: usize,
    overlap: f64,
) -> (Vec<f64>, Vec<Complex64>) {
    let n = x.len().min(y.len());
    let nper = nperseg.min(n).max(2);
    let step = ((nper as f64 * (1.0 - overlap)).round() as usize).max(1);
    let win: Vec<f64> = (0..nper)
        .map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / nper as f64).cos())
        .collect();
    let wss: f64 = win.iter().map(|w| w * w).sum();
    let fft = FftPlanner::new().plan_fft_forward(nper);
    let nf = nper / 2 + 1;
    let mut acc = vec![Complex64::new(0.0, 0.0); nf];
    let mut count = 0usize;
    let mut start = 0;
    while start + nper <= n {
        let seg = |s: &[f64]| {
            let mean = s.iter().sum::<f64>() / nper as f64;
            let mut b: Vec<Complex64> = s
                .iter()
                .zip(&win)
                .map(|(v, w)| Complex64::new((v - mean) * w, 0.0))
                .collect();
            fft.process(&mut b);
            b
        };
        let bx = seg(&x[start..start + nper]);
        let by = seg(&y[start..start + nper]);
        for k in 0..nf {
            acc[k] += bx[k].conj() * by[k];
        }
        count += 1;
        start += step;
    }
    let scale = 1.0 / (fs * wss * count.max(1) as f64);
    let f = (0..nf).map(|k| k as f64 * fs / nper as f64).collect();
    let p = acc
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let two = if k == 0 || (nper.is_multiple_of(2) && k == nf - 1) {
                1.0
            } else {
                2.0
            };
            c * (two * scale)
        })
        .collect();
    (f, p)
}

/// Squared modulus of the mechanical admittance function, eq. 3.17:
/// `|H(f)|² = Ks² S_XX(f) / S_FF(f)` (dimensionless; 1 at f → 0 for a bare structure).
pub fn maf_squared(sxx: &[f64], sff: &[f64], ks: f64) -> Vec<f64> {
    sxx.iter()
        .zip(sff)
        .map(|(x, f)| if *f > 0.0 { ks * ks * x / f } else { f64::NAN })
        .collect()
}

/// The H1 estimate of the squared MAF, `Ks² |S_FX(f)|² / S_FF(f)²`: eq. 3.17 for a linear system,
/// with the part of the response not coherent with the force averaged out (far less scatter than
/// `S_XX / S_FF` from the same record).
pub fn maf_squared_h1(sfx: &[Complex64], sff: &[f64], ks: f64) -> Vec<f64> {
    sfx.iter()
        .zip(sff)
        .map(|(x, f)| {
            if *f > 0.0 {
                ks * ks * x.norm_sqr() / (f * f)
            } else {
                f64::NAN
            }
        })
        .collect()
}

/// Squared MAF of a force–displacement record: eq. 3.17 and its H1 estimate, with frequencies.
#[derive(Debug, Clone)]
pub struct MafEstimate {
    /// Frequencies, Hz.
    pub f: Vec<f64>,
    /// Eq. 3.17, `Ks² S_XX / S_FF`.
    pub eq317: Vec<f64>,
    /// H1, `Ks² |S_FX|² / S_FF²` ([`maf_squared_h1`]).
    pub h1: Vec<f64>,
}

/// Welch segment length for a MAF of `n` samples at `fs`: the largest power of two (at least
/// 256) of at most 82 s and at most a quarter of the record — 0.012 Hz resolution, and enough
/// segments (50 % overlap) to average the estimate.
pub fn maf_segment(n: usize, fs: f64) -> usize {
    let mut nper = 256usize;
    while nper * 2 <= n / 4 && (nper * 2) as f64 <= 82.0 * fs {
        nper *= 2;
    }
    nper
}

/// The squared MAF of displacement `x` under force `force` (sampled at `fs`), Hann segments of
/// `nperseg` samples with 50 % overlap.
pub fn maf_estimate(x: &[f64], force: &[f64], fs: f64, ks: f64, nperseg: usize) -> MafEstimate {
    let (f, sxx) = welch(x, fs, nperseg, 0.5);
    let (_, sff) = welch(force, fs, nperseg, 0.5);
    let (_, sfx) = welch_cross(force, x, fs, nperseg, 0.5);
    MafEstimate {
        eq317: maf_squared(&sxx, &sff, ks),
        h1: maf_squared_h1(&sfx, &sff, ks),
        f,
    }
}

/// The two largest maxima of a response curve on either side of a frequency and the lowest value
/// between them (see [`split_peaks`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplitPeaks {
    /// Largest value below the split frequency: (f, value).
    pub lower: (f64, f64),
    /// Largest value above it: (f, value).
    pub upper: (f64, f64),
    /// Smallest value between the two: (f, value).
    pub dip: (f64, f64),
}

impl SplitPeaks {
    /// Dip over the smaller peak: well below 1 for a double-peaked curve (a TLD near its optimal
    /// damping), 1 when one side has no maximum of its own (a single, possibly skewed peak).
    pub fn dip_ratio(&self) -> f64 {
        self.dip.1 / self.lower.1.min(self.upper.1)
    }
}

/// Largest values of `y(f)` on `[lo, split)` and on `(split, hi]`, and the minimum between them —
/// how a squared MAF is read for the double peak of a structure with a tuned damper around the
/// structure's frequency `split` (thesis §3.4.1, §5.4.3). `None` if either side has no sample.
pub fn split_peaks(f: &[f64], y: &[f64], split: f64, lo: f64, hi: f64) -> Option<SplitPeaks> {
    let argmax = |keep: &dyn Fn(f64) -> bool| {
        (0..f.len())
            .filter(|&i| keep(f[i]) && y[i].is_finite())
            .max_by(|&a, &b| y[a].total_cmp(&y[b]))
    };
    let a = argmax(&|x| x >= lo && x < split)?;
    let b = argmax(&|x| x > split && x <= hi)?;
    let d = (a..=b).min_by(|&p, &q| y[p].total_cmp(&y[q]))?;
    Some(SplitPeaks {
        lower: (f[a], y[a]),
        upper: (f[b], y[b]),
        dip: (f[d], y[d]),
    })
}

/// Effective damping, eq. 5.11: `ζ_eff = ζ_s (σ_x / σ_x,damped)²` — the damping the bare structure
/// would need to respond as the TLD-equipped one (σ_x: bare RMS, e.g. from [`sdof_rms_flat`]).
pub fn effective_damping(zeta_s: f64, sigma_bare: f64, sigma_damped: f64) -> f64 {
    zeta_s * (sigma_bare / sigma_damped).powi(2)
}

/// Effective damping from the area under the squared MAF: for an SDOF
/// `∫ |H(f)|² df = π f_s / (4 ζ)`, so `ζ_eff = π f_s / (4 ∫ |H|² df)` (trapezoid over `f`; the MAF
/// should be resolved and cover the response band).
pub fn effective_damping_from_maf(f: &[f64], maf2: &[f64], f_s: f64) -> f64 {
    let area = trapz(f, maf2);
    PI * f_s / (4.0 * area)
}

/// Trapezoidal integral of `y(x)` (NaN entries are skipped).
pub fn trapz(x: &[f64], y: &[f64]) -> f64 {
    x.windows(2)
        .zip(y.windows(2))
        .filter(|(_, yy)| yy[0].is_finite() && yy[1].is_finite())
        .map(|(xx, yy)| 0.5 * (xx[1] - xx[0]) * (yy[0] + yy[1]))
        .sum()
}

/// FRF of an SDOF, displacement per force: `H(ω) = 1 / (Ks − Ms ω² + i Cs ω)`, m/N.
pub fn sdof_frf(ms: f64, cs: f64, ks: f64, omega: f64) -> Complex64 {
    Complex64::new(1.0, 0.0) / Complex64::new(ks - ms * omega * omega, cs * omega)
}

/// Analytic RMS displacement and acceleration of the bare SDOF `Ms Xdd + Cs Xd + Ks X = F` under a
/// flat one-sided force PSD `s0` (N²/Hz) on `[f_lo, f_hi]` Hz:
/// `σ_X² = ∫ S0 |H(2πf)|² df`, `σ_A² = ∫ S0 (2πf)⁴ |H|² df` (adaptive Simpson). This is the σ_x of
/// eq. 5.11 "computed analytically from the same force spectrum".
pub fn sdof_rms_flat(ms: f64, cs: f64, ks: f64, s0: f64, f_lo: f64, f_hi: f64) -> (f64, f64) {
    let h2 = |f: f64| sdof_frf(ms, cs, ks, 2.0 * PI * f).norm_sqr();
    let vx = s0 * integrate(&h2, f_lo, f_hi, 1e-10);
    let va = s0 * integrate(&|f: f64| (2.0 * PI * f).powi(4) * h2(f), f_lo, f_hi, 1e-10);
    (vx.sqrt(), va.sqrt())
}

/// Adaptive Simpson integral of `f` on `[a, b]` with relative tolerance `rtol` (pre-split into 256
/// panels so sharp resonance peaks are seen).
pub fn integrate(f: &dyn Fn(f64) -> f64, a: f64, b: f64, rtol: f64) -> f64 {
    let n = 256;
    let h = (b - a) / n as f64;
    let mut total = 0.0;
    for i in 0..n {
        let (x0, x1) = (a + i as f64 * h, a + (i + 1) as f64 * h);
        let (f0, f1, fm) = (f(x0), f(x1), f(0.5 * (x0 + x1)));
        let s = (x1 - x0) / 6.0 * (f0 + 4.0 * fm + f1);
        total += simpson_rec(f, x0, x1, f0, fm, f1, s, rtol * s.abs().max(1e-300), 40);
    }
    total
}

#[allow(clippy::too_many_arguments)]
fn simpson_rec(
    f: &dyn Fn(f64) -> f64,
    a: f64,
    b: f64,
    fa: f64,
    fm: f64,
    fb: f64,
    whole: f64,
    tol: f64,
    depth: u32,
) -> f64 {
    let m = 0.5 * (a + b);
    let (lm, rm) = (f(0.5 * (a + m)), f(0.5 * (m + b)));
    let left = (m - a) / 6.0 * (fa + 4.0 * lm + fm);
    let right = (b - m) / 6.0 * (fm + 4.0 * rm + fb);
    let delta = left + right - whole;
    if depth == 0 || delta.abs() <= 15.0 * tol {
        return left + right + delta / 15.0;
    }
    simpson_rec(f, a, m, fa, lm, fm, left, 0.5 * tol, depth - 1)
        + simpson_rec(f, m, b, fm, rm, fb, right, 0.5 * tol, depth - 1)
}

/// Energy dissipated per cycle, eq. 6.31: `E = ∮ F dX` over each full cycle of period `period`
/// (trapezoid in X). `force` must be the force the base (structure/shake table) exerts on the
/// absorbing system, e.g. `m_TMD ax − Fx` for the TMD–TLD (eq. 6.30) or `−Fx` for the TLD alone, so
/// dissipation is positive. Returns one value per complete cycle after `skip` s.
pub fn energy_per_cycle(
    t: &[f64],
    force: &[f64],
    disp: &[f64],
    period: f64,
    skip: f64,
) -> Vec<f64> {
    let mut out = Vec::new();
    let Some(&t_last) = t.last() else {
        return out;
    };
    let eps = 1e-9 * period;
    let mut c = ((skip / period) - 1e-9).ceil().max(0.0);
    let mut i = 1;
    while (c + 1.0) * period <= t_last + eps {
        let (ta, tb) = (c * period - eps, (c + 1.0) * period + eps);
        let mut e = 0.0;
        while i < t.len() && t[i] <= tb {
            if t[i - 1] >= ta {
                e += 0.5 * (force[i] + force[i - 1]) * (disp[i] - disp[i - 1]);
            }
            i += 1;
        }
        out.push(e);
        c += 1.0;
    }
    out
}

/// Energy per cycle normalised by the maximum kinetic energy of the masses moving rigidly with the
/// base, eq. 6.32: `E / (0.5 m_total V0²)`, `V0` = base velocity amplitude.
pub fn normalised_energy(e: f64, m_total: f64, v0: f64) -> f64 {
    e / (0.5 * m_total * v0 * v0)
}

/// Steady-state per-cycle peaks for a sweep run: the maximum and minimum of `x` in each full cycle of
/// `period` (from t = 0), averaged over the last `last_cycles` complete cycles → `(mean max, mean min)`.
pub fn cycle_peaks(t: &[f64], x: &[f64], period: f64, last_cycles: usize) -> (f64, f64) {
    let mut maxs = Vec::new();
    let mut mins = Vec::new();
    let mut cur = 0i64;
    let (mut mx, mut mn) = (f64::NEG_INFINITY, f64::INFINITY);
    for (ti, xi) in t.iter().zip(x) {
        let c = ((ti / period) + 1e-9).floor() as i64;
        if c > cur {
            if mx.is_finite() {
                maxs.push(mx);
                mins.push(mn);
            }
            cur = c;
            mx = f64::NEG_INFINITY;
            mn = f64::INFINITY;
        }
        mx = mx.max(*xi);
        mn = mn.min(*xi);
    }
    let n = last_cycles.min(maxs.len()).max(1);
    if maxs.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let k = maxs.len() - n;
    (
        maxs[k..].iter().sum::<f64>() / n as f64,
        mins[k..].iter().sum::<f64>() / n as f64,
    )
}

/// Normalised error between a model curve `x_m` and a reference curve `x_e` sampled at the same
/// frequencies, eq. 2.28: `E = sqrt( Σ (x_m,i − x_e,i)² / Σ x_e,i² )` (Love & Tait 2013; E < 0.10
/// acceptable). The square root is our reading of the thesis's garbled equation (an inference, tagged \[INF\] in the notes); use
/// [`normalised_error_squared`] for the form without it.
pub fn normalised_error(x_m: &[f64], x_e: &[f64]) -> f64 {
    normalised_error_squared(x_m, x_e).sqrt()
}

/// `Σ (x_m,i − x_e,i)² / Σ x_e,i²` (eq. 2.28 without the square root).
pub fn normalised_error_squared(x_m: &[f64], x_e: &[f64]) -> f64 {
    let num: f64 = x_m.iter().zip(x_e).map(|(a, b)| (a - b).powi(2)).sum();
    let den: f64 = x_e.iter().map(|b| b * b).sum();
    num / den
}

/// Linear interpolation of the curve `(xs, ys)` (xs ascending) at `x` (clamped at the ends) — to
/// bring two frequency-response curves to common frequencies before [`normalised_error`].
pub fn interp(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    if x <= xs[0] {
        return ys[0];
    }
    if x >= xs[xs.len() - 1] {
        return ys[ys.len() - 1];
    }
    let i = xs.partition_point(|v| *v <= x) - 1;
    let w = (x - xs[i]) / (xs[i + 1] - xs[i]);
    ys[i] * (1.0 - w) + ys[i + 1] * w
}

/// Wave-height spectrum: Welch PSD of a wave-height record (m²/Hz) — [`welch`] under its own name.
pub fn wave_spectrum(eta: &[f64], fs: f64, nperseg: usize) -> (Vec<f64>, Vec<f64>) {
    welch(eta, fs, nperseg, 0.5)
}

/// Decimate by an integer factor `k` (keeps every k-th sample; low-pass first if needed).
pub fn decimate(x: &[f64], k: usize) -> Vec<f64> {
    x.iter().step_by(k.max(1)).copied().collect()
}

/// Second-order Butterworth low-pass (bilinear transform), applied forward and backward
/// (zero phase, like `filtfilt`) — the thesis filters records at 5 Hz (§2.4, §3.3).
pub fn lowpass(x: &[f64], fs: f64, fc: f64) -> Vec<f64> {
    let k = (PI * fc / fs).tan();
    let norm = 1.0 / (1.0 + std::f64::consts::SQRT_2 * k + k * k);
    let b0 = k * k * norm;
    let (b1, b2) = (2.0 * b0, b0);
    let a1 = 2.0 * (k * k - 1.0) * norm;
    let a2 = (1.0 - std::f64::consts::SQRT_2 * k + k * k) * norm;
    let pass = |inp: &[f64]| {
        let mut out = vec![0.0; inp.len()];
        let v0 = inp.first().copied().unwrap_or(0.0);
        let (mut x1, mut x2, mut y1, mut y2) = (v0, v0, v0, v0);
        for (i, &x0) in inp.iter().enumerate() {
            let y0 = b0 * x0 + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
            out[i] = y0;
            x2 = x1;
            x1 = x0;
            y2 = y1;
            y1 = y0;
        }
        out
    };
    let mut y = pass(x);
    y.reverse();
    let mut z = pass(&y);
    z.reverse();
    z
}

/// Damping ratio from a free decay: mean logarithmic decrement of successive positive peaks of `x`
/// (`ζ ≈ δ / sqrt(4π² + δ²)`), skipping the first `skip_peaks` peaks. `None` if fewer than two peaks.
pub fn decay_damping(x: &[f64], skip_peaks: usize) -> Option<f64> {
    let peaks: Vec<f64> = x
        .windows(3)
        .filter(|w| w[1] > w[0] && w[1] >= w[2] && w[1] > 0.0)
        .map(|w| w[1])
        .skip(skip_peaks)
        .collect();
    if peaks.len() < 2 {
        return None;
    }
    let delta = (peaks[0] / peaks[peaks.len() - 1]).ln() / (peaks.len() - 1) as f64;
    Some(delta / (4.0 * PI * PI + delta * delta).sqrt())
}

/// Equivalent mode-1 damping ratio from random records, thesis eq. 5.23 (Love & Tait):
/// `ζ_1 = −Γ E[Ẍ q̇] / (2 ω_1 E[q̇²])`, with `acc` the tank acceleration, `q` the (low-pass filtered,
/// §5.5.1: cut-off 1.5 ω_1) wall wave height at x = L in our sign convention (`q = Γ X_1`),
/// `gamma` = Γ_1 ([`crate::mech::RectTank::participation`]), sampled at `fs`. Derived from the mode-1
/// equation `ẍ_r + 2ζωẋ_r + ω²x_r = −Ẍ` multiplied by `ẋ_r` and averaged (stationary response).
pub fn damping_from_records(acc: &[f64], q: &[f64], fs: f64, gamma: f64, omega1: f64) -> f64 {
    let n = acc.len().min(q.len());
    let (mut num, mut den) = (0.0, 0.0);
    for i in 1..n - 1 {
        let qd = (q[i + 1] - q[i - 1]) * 0.5 * fs;
        num += acc[i] * qd;
        den += qd * qd;
    }
    -gamma * num / (2.0 * omega1 * den)
}

/// Steady-state sweep summary for one excitation frequency (thesis §2.4, eq. 2.26–2.27).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepPoint {
    /// Mean per-cycle maximum / minimum of the wave height, m.
    pub eta_max: f64,
    /// See `eta_max`.
    pub eta_min: f64,
    /// Mean per-cycle max / min of the normalised water force `Fx / (m_w ω² X0)`.
    pub force_max: f64,
    /// See `force_max`.
    pub force_min: f64,
    /// Mean per-cycle max / min of the normalised sloshing force `(Fx + m_w ax)/(m_w ω² X0)`
    /// (water force minus the rigid-liquid inertia `−m_w ax`, eq. 2.27 in the docs/fmu.md sign
    /// convention).
    pub slosh_max: f64,
    /// See `slosh_max`.
    pub slosh_min: f64,
}

/// Per-cycle peak averages over the last `last_cycles` full cycles of a shake-table record (`t`,
/// wave height `eta`, force `fx`, base acceleration `ax`) at circular frequency `omega`, amplitude `x0`.
#[allow(clippy::too_many_arguments)]
pub fn sweep_point(
    t: &[f64],
    eta: &[f64],
    fx: &[f64],
    ax: &[f64],
    m_w: f64,
    x0: f64,
    omega: f64,
    last_cycles: usize,
) -> SweepPoint {
    let period = 2.0 * PI / omega;
    let norm = m_w * omega * omega * x0;
    let fnorm: Vec<f64> = fx.iter().map(|f| f / norm).collect();
    let snorm: Vec<f64> = fx
        .iter()
        .zip(ax)
        .map(|(f, a)| (f + m_w * a) / norm)
        .collect();
    let (eta_max, eta_min) = cycle_peaks(t, eta, period, last_cycles);
    let (force_max, force_min) = cycle_peaks(t, &fnorm, period, last_cycles);
    let (slosh_max, slosh_min) = cycle_peaks(t, &snorm, period, last_cycles);
    SweepPoint {
        eta_max,
        eta_min,
        force_max,
        force_min,
        slosh_max,
        slosh_min,
    }
}
