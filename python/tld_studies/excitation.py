"""Excitation signals, operation for operation as the Rust crate's ``tld_cosim::excitation``.

* :class:`BandLimitedNoise` — flat-spectrum force on ``[f_lo, f_hi]`` with RMS ``sigma``
  (thesis §3.4.1): equal-amplitude cosines on every frequency bin of the repeat period, phases from
  :class:`SplitMix64` seeded with ``seed``, evaluated once by an inverse FFT on a grid at ``fs`` and
  linearly interpolated. The phases are the Rust ones to the bit; numpy's inverse FFT and rustfft
  round differently (~1e-16 relative), so the samples agree to that level.
* :class:`TransientSegment` — a segment of the noise scaled to a peak force (thesis §3.4.2).
* :class:`SineBase` — ``X0 r(t) sin(ωt)`` base displacement with an optional half-cosine ramp
  ``r(t)`` (no velocity jump at the start).
* :class:`Chirp` — linear sine sweep of the base displacement from ``f0`` to ``f1`` Hz over
  ``duration`` s; a stepped sweep is a study over ``excitation.f_hz`` of :class:`SineBase` runs.

Forces excite the SDOF structure, base motions the pendulum (see :mod:`tld_studies.structure`).
"""

import math

import numpy as np

TWO_PI = 2.0 * math.pi


class SplitMix64:
    """SplitMix64 generator (Steele, Lea & Flood 2014), wrapping u64 arithmetic as the Rust one."""

    MASK = (1 << 64) - 1

    def __init__(self, seed):
        self.state = seed & self.MASK

    def next_u64(self):
        """Next 64-bit output."""
        self.state = (self.state + 0x9E3779B97F4A7C15) & self.MASK
        z = self.state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & self.MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & self.MASK
        return z ^ (z >> 31)

    def next_f64(self):
        """Next uniform value in [0, 1): ``(next_u64() >> 11) * 2**-53``."""
        return (self.next_u64() >> 11) * (1.0 / (1 << 53))


def _interp_periodic(samples, fs, period, t):
    tt = math.fmod(t, period)
    if tt < 0.0:
        tt += period
    tt *= fs
    n = len(samples)
    i = int(math.floor(tt)) % n
    j = (i + 1) % n
    w = tt - math.floor(tt)
    return samples[i] * (1.0 - w) + samples[j] * w


class BandLimitedNoise:
    """Band-limited white noise on ``[f_lo, f_hi]`` Hz with RMS ``sigma``, repeating every
    ``period`` s, sampled at ``fs`` Hz, phases from ``seed``."""

    def __init__(self, f_lo, f_hi, sigma, period, fs, seed):
        if not (f_hi > f_lo >= 0.0):
            raise ValueError("excitation: need 0 <= f_lo < f_hi")
        if not fs > 2.0 * f_hi:
            raise ValueError("excitation: fs must exceed twice f_hi")
        n = int(round(period * fs))
        period = n / fs
        df = 1.0 / period
        k_lo = max(math.ceil(f_lo / df), 1)
        k_hi = min(math.floor(f_hi / df), (n - 1) // 2)
        if k_hi < k_lo:
            raise ValueError("excitation: the band contains no frequency bin; increase period")
        nc = k_hi - k_lo + 1
        amp = sigma * math.sqrt(2.0 / nc)
        rng = SplitMix64(seed)
        spec = np.zeros(n, dtype=complex)
        for k in range(k_lo, k_hi + 1):
            phi = rng.next_f64() * 2.0 * math.pi
            c = 0.5 * amp * complex(math.cos(phi), math.sin(phi))
            spec[k] = c
            spec[n - k] = c.conjugate()
        self.samples = (np.fft.ifft(spec) * n).real.tolist()
        self.fs, self.period = fs, period
        self.f_lo, self.f_hi, self.sigma = f_lo, f_hi, sigma

    def psd_level(self):
        """One-sided flat PSD level ``S0 = sigma**2 / (f_hi - f_lo)``, N²/Hz."""
        return self.sigma * self.sigma / (self.f_hi - self.f_lo)

    def __call__(self, t):
        return _interp_periodic(self.samples, self.fs, self.period, t)


class TransientSegment:
    """``[t_start, t_start + length]`` of ``source`` (sampled at ``fs``) scaled so that
    ``max |F| = f0``, applied from ``t_on``; zero elsewhere."""

    def __init__(self, source, t_start, length, f0, fs, t_on=0.0):
        n = int(round(length * fs)) + 1
        s = [source(t_start + i / fs) for i in range(n)]
        peak = max(abs(v) for v in s)
        if peak > 0.0:
            s = [v * (f0 / peak) for v in s]
        self.samples, self.fs, self.t_on = s, fs, t_on

    def __call__(self, t):
        tt = (t - self.t_on) * self.fs
        last = len(self.samples) - 1
        if tt < 0.0 or tt > last:
            return 0.0
        i = min(int(math.floor(tt)), last - 1)
        w = tt - i
        return self.samples[i] * (1.0 - w) + self.samples[i + 1] * w


class SineBase:
    """Base displacement ``X0 r(t) sin(2π f t)`` with a half-cosine ramp of ``ramp_cycles``
    cycles (``r = 1`` without a ramp)."""

    def __init__(self, x0, f_hz, ramp_cycles=0.0):
        self.x0, self.omega, self.ramp_cycles = x0, TWO_PI * f_hz, ramp_cycles

    def _envelope(self, t):
        tr = self.ramp_cycles * 2.0 * math.pi / self.omega
        if self.ramp_cycles <= 0.0 or t >= tr:
            return 1.0, 0.0, 0.0
        if t <= 0.0:
            return 0.0, 0.0, 0.0
        a = math.pi / tr
        return 0.5 * (1.0 - math.cos(a * t)), 0.5 * a * math.sin(a * t), 0.5 * a * a * math.cos(a * t)

    def disp(self, t):
        """Base displacement, m."""
        r, _, _ = self._envelope(t)
        return self.x0 * r * math.sin(self.omega * t)

    def acc(self, t):
        """Base acceleration, m/s²."""
        r, rd, rdd = self._envelope(t)
        w = self.omega
        s, c = math.sin(w * t), math.cos(w * t)
        return self.x0 * (rdd * s + 2.0 * rd * w * c - r * w * w * s)


class Chirp:
    """Linear sweep ``X0 sin φ(t)``, ``φ = 2π (f0 t + (f1 − f0) t² / (2 T))`` for ``t ≤ T``, then
    steady at ``f1``."""

    def __init__(self, x0, f0, f1, duration):
        self.x0, self.f0, self.f1, self.duration = x0, f0, f1, duration

    def _phase(self, t):
        t = max(t, 0.0)
        k = (self.f1 - self.f0) / self.duration
        if t <= self.duration:
            return TWO_PI * (self.f0 * t + 0.5 * k * t * t), TWO_PI * (self.f0 + k * t), TWO_PI * k
        pe = TWO_PI * (self.f0 * self.duration + 0.5 * k * self.duration ** 2)
        return pe + TWO_PI * self.f1 * (t - self.duration), TWO_PI * self.f1, 0.0

    def disp(self, t):
        """Base displacement, m."""
        return self.x0 * math.sin(self._phase(t)[0])

    def acc(self, t):
        """Base acceleration, m/s²."""
        p, w, wd = self._phase(t)
        return self.x0 * (wd * math.cos(p) - w * w * math.sin(p))


class FixedBase:
    """No base motion."""

    def disp(self, t):
        return 0.0

    def acc(self, t):
        return 0.0


def zero_force(t):
    """No external force."""
    return 0.0


NOISE_DEFAULTS = {"seed": 0, "f_lo": 0.2, "f_hi": 1.2, "period": 4096.0, "fs": 50.0}
"""Defaults of a ``noise`` excitation (the thesis band 0.2–1.2 Hz; as ``tld cosim``)."""

FORCE_KINDS = ("none", "noise", "transient")
BASE_KINDS = ("none", "sine", "chirp")


def _require(cfg, kind, names, optional=()):
    missing = [n for n in names if n not in cfg]
    unknown = [n for n in cfg if n not in names and n not in optional and n != "kind"]
    problems = [f"excitation.{n}: missing for kind '{kind}'" for n in missing]
    problems += [f"excitation.{n}: unknown field for kind '{kind}'" for n in unknown]
    if problems:
        raise ValueError("; ".join(problems))


def noise_of(cfg):
    """The :class:`BandLimitedNoise` of a ``noise`` excitation table, ``None`` for other kinds."""
    if cfg.get("kind") != "noise":
        return None
    _require(cfg, "noise", ["sigma"], optional=NOISE_DEFAULTS)
    p = {**NOISE_DEFAULTS, **cfg}
    return BandLimitedNoise(p["f_lo"], p["f_hi"], p["sigma"], p["period"], p["fs"], int(p["seed"]))


def force_of(cfg):
    """External force ``F_ext(t)`` of an excitation table (kinds ``none``, ``noise``,
    ``transient``), the schema of ``tld cosim``'s ``[excitation]``."""
    kind = cfg.get("kind", "none")
    if kind == "none":
        _require(cfg, kind, [])
        return zero_force
    if kind == "noise":
        return noise_of(cfg)
    if kind == "transient":
        _require(cfg, kind, ["f0"], optional=("t_start", "length", "seed"))
        src = BandLimitedNoise(0.2, 1.2, 1.0, 4096.0, 50.0, int(cfg.get("seed", 0)))
        return TransientSegment(src, cfg.get("t_start", 0.0), cfg.get("length", 35.0), cfg["f0"], 50.0, 0.0)
    raise ValueError(f"excitation.kind: '{kind}' is not a force (an SDOF takes {', '.join(FORCE_KINDS)})")


def base_of(cfg):
    """Base motion of an excitation table (kinds ``none``, ``sine``, ``chirp``)."""
    kind = cfg.get("kind", "none")
    if kind == "none":
        _require(cfg, kind, [])
        return FixedBase()
    if kind == "sine":
        _require(cfg, kind, ["x0", "f_hz"], optional=("ramp_cycles",))
        return SineBase(cfg["x0"], cfg["f_hz"], cfg.get("ramp_cycles", 0.0))
    if kind == "chirp":
        _require(cfg, kind, ["x0", "f0", "f1", "duration"])
        return Chirp(cfg["x0"], cfg["f0"], cfg["f1"], cfg["duration"])
    raise ValueError(f"excitation.kind: '{kind}' is not a base motion (a pendulum takes {', '.join(BASE_KINDS)})")
