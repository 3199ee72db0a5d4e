"""Post-processing of a record, as the Rust crate's ``tld_cosim::post`` computes it: RMS and
peaks after a skipped start, the analytic RMS of the bare SDOF under a flat force spectrum and the
effective damping of thesis eq. 5.11, ``ζ_eff = ζ_s (σ_x / σ_x,damped)²``.
"""

import math


def skip_index(fs, skip):
    """Index of the first sample at or after ``skip`` s of a record sampled at ``fs`` Hz."""
    return max(math.ceil(skip * fs - 1e-9), 0)


def rms(x, fs, skip):
    """Root-mean-square of ``x`` after ``skip`` s (the mean is not removed); NaN if empty."""
    x = x[min(skip_index(fs, skip), len(x)):]
    if len(x) == 0:
        return math.nan
    return math.sqrt(sum(v * v for v in x) / len(x))


def peak(x, fs, skip):
    """Largest ``|x|`` after ``skip`` s (0 if empty)."""
    return max((abs(v) for v in x[min(skip_index(fs, skip), len(x)):]), default=0.0)


def _simpson_rec(f, a, b, fa, fm, fb, whole, tol, depth):
    m = 0.5 * (a + b)
    lm, rm = f(0.5 * (a + m)), f(0.5 * (m + b))
    left = (m - a) / 6.0 * (fa + 4.0 * lm + fm)
    right = (b - m) / 6.0 * (fm + 4.0 * rm + fb)
    delta = left + right - whole
    if depth == 0 or abs(delta) <= 15.0 * tol:
        return left + right + delta / 15.0
    return (_simpson_rec(f, a, m, fa, lm, fm, left, 0.5 * tol, depth - 1)
            + _simpson_rec(f, m, b, fm, rm, fb, right, 0.5 * tol, depth - 1))


def integrate(f, a, b, rtol):
    """Adaptive Simpson integral of ``f`` on ``[a, b]`` (256 panels first, so that a sharp
    resonance peak is seen)."""
    n = 256
    h = (b - a) / n
    total = 0.0
    for i in range(n):
        x0, x1 = a + i * h, a + (i + 1) * h
        f0, f1, fm = f(x0), f(x1), f(0.5 * (x0 + x1))
        s = (x1 - x0) / 6.0 * (f0 + 4.0 * fm + f1)
        total += _simpson_rec(f, x0, x1, f0, fm, f1, s, rtol * max(abs(s), 1e-300), 40)
    return total


def sdof_rms_flat(ms, cs, ks, s0, f_lo, f_hi):
    """Analytic RMS displacement and acceleration of the bare SDOF under a flat one-sided force
    PSD ``s0`` (N²/Hz) on ``[f_lo, f_hi]`` Hz: ``σ_X² = ∫ S0 |H|² df``, ``σ_A² = ∫ S0 ω⁴ |H|² df``,
    ``H = 1 / (Ks − Ms ω² + i Cs ω)`` — the σ_x of eq. 5.11."""

    def h2(f):
        w = 2.0 * math.pi * f
        return 1.0 / abs(complex(ks - ms * w * w, cs * w)) ** 2

    vx = s0 * integrate(h2, f_lo, f_hi, 1e-10)
    va = s0 * integrate(lambda f: (2.0 * math.pi * f) ** 4 * h2(f), f_lo, f_hi, 1e-10)
    return math.sqrt(vx), math.sqrt(va)


def effective_damping(zeta_s, sigma_bare, sigma_damped):
    """Eq. 5.11: the damping ratio the bare structure would need to respond as the damped one."""
    return zeta_s * (sigma_bare / sigma_damped) ** 2
