"""Python port of the tld-cosim staggered co-simulation master (cosim/src/master.rs), for FMPy users.

Same algorithm, same numbers as the Rust crate (to ~1e-12 relative; tested by test_parity.py):

* Runge-Kutta-Gill structure step with the TLD outputs of t_n held (thesis ch. 3, 5, 6),
* new absolute tank acceleration (ax, az) at t_{n+1} from the new state, the excitation at t_{n+1}
  and the held TLD force,
* TLD step of dt with (ax, az) held -> force for the next step.

A TLD is any object with ``step(dt, ax, az) -> (fx, fz, (eta_left, eta_center, eta_right))`` and
``initial_output()`` (same tuple); ``FmuTld`` wraps an FMPy ``FMU2Slave`` of TunedLiquidDamper.fmu.
Sign convention (DESIGN §2): rigid liquid Fx = -m_w ax; SDOF Ms Xdd + Cs Xd + Ks X = F_ext + Fx.
"""

import math

import numpy as np

SQ = math.sqrt(0.5)  # = Rust FRAC_1_SQRT_2 to the last bit (1/sqrt(2.0) is one ulp lower)


def rk_gill_step(f, t, y, h):
    """One Runge-Kutta-Gill step of y' = f(t, y) (y: list of floats), as cosim/src/rk.rs."""
    a, b = 1.0 - SQ, 1.0 + SQ
    n = len(y)
    k1 = [h * v for v in f(t, y)]
    y1 = [y[i] + 0.5 * k1[i] for i in range(n)]
    k2 = [h * v for v in f(t + 0.5 * h, y1)]
    y2 = [y[i] + (-0.5 + SQ) * k1[i] + a * k2[i] for i in range(n)]
    k3 = [h * v for v in f(t + 0.5 * h, y2)]
    y3 = [y[i] + (-SQ) * k2[i] + b * k3[i] for i in range(n)]
    k4 = [h * v for v in f(t + h, y3)]
    return [y[i] + (1.0 / 6.0) * k1[i] + (a / 3.0) * k2[i] + (b / 3.0) * k3[i] + (1.0 / 6.0) * k4[i]
            for i in range(n)]


class SplitMix64:
    """SplitMix64 generator, identical to tld_cosim::excitation::SplitMix64."""
    M = (1 << 64) - 1

    def __init__(self, seed):
        self.s = seed & self.M

    def next_u64(self):
        self.s = (self.s + 0x9E3779B97F4A7C15) & self.M
        z = self.s
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & self.M
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & self.M
        return z ^ (z >> 31)

    def next_f64(self):
        return (self.next_u64() >> 11) * (1.0 / (1 << 53))


class BandLimitedNoise:
    """Band-limited white noise, identical to tld_cosim::excitation::BandLimitedNoise."""

    def __init__(self, f_lo, f_hi, sigma, period, fs, seed):
        n = int(round(period * fs))
        period = n / fs
        df = 1.0 / period
        k_lo = max(math.ceil(f_lo / df), 1)
        k_hi = min(math.floor(f_hi / df), (n - 1) // 2)
        nc = k_hi - k_lo + 1
        amp = sigma * math.sqrt(2.0 / nc)
        rng = SplitMix64(seed)
        spec = np.zeros(n, dtype=complex)
        for k in range(k_lo, k_hi + 1):
            phi = rng.next_f64() * 2.0 * math.pi
            c = 0.5 * amp * complex(math.cos(phi), math.sin(phi))
            spec[k] = c
            spec[n - k] = c.conjugate()
        self.samples = (np.fft.ifft(spec) * n).real
        self.fs, self.period, self.n = fs, period, n
        self.s0 = sigma * sigma / (f_hi - f_lo)

    def __call__(self, t):
        tt = math.fmod(t, self.period)
        if tt < 0.0:
            tt += self.period
        tt *= self.fs
        i = int(math.floor(tt)) % self.n
        j = (i + 1) % self.n
        w = tt - math.floor(tt)
        return self.samples[i] * (1.0 - w) + self.samples[j] * w


class SineBase:
    """X0 r(t) sin(w t) with a half-cosine ramp of ramp_cycles cycles (tld_cosim::SineBase)."""

    def __init__(self, x0, f_hz, ramp_cycles=0.0):
        self.x0, self.w, self.rc = x0, 2.0 * math.pi * f_hz, ramp_cycles

    def _env(self, t):
        tr = self.rc * 2.0 * math.pi / self.w
        if self.rc <= 0.0 or t >= tr:
            return 1.0, 0.0, 0.0
        if t <= 0.0:
            return 0.0, 0.0, 0.0
        a = math.pi / tr
        return 0.5 * (1.0 - math.cos(a * t)), 0.5 * a * math.sin(a * t), 0.5 * a * a * math.cos(a * t)

    def disp(self, t):
        r, _, _ = self._env(t)
        return self.x0 * r * math.sin(self.w * t)

    def acc(self, t):
        r, rd, rdd = self._env(t)
        w = self.w
        s, c = math.sin(w * t), math.cos(w * t)
        return self.x0 * (rdd * s + 2.0 * rd * w * c - r * w * w * s)


class Sdof:
    """Ms Xdd + Cs Xd + Ks X = F_ext(t) + Fx (tld_cosim::Sdof)."""

    def __init__(self, ms, cs, ks, force=None, x=0.0, v=0.0):
        self.ms, self.cs, self.ks = ms, cs, ks
        self.force = force or (lambda t: 0.0)
        self.x, self.v = x, v

    def _acc(self, t, x, v, fx):
        return (self.force(t) + fx - self.cs * v - self.ks * x) / self.ms

    def step(self, t, dt, out):
        fx = out[0]
        self.x, self.v = rk_gill_step(lambda tt, y: [y[1], self._acc(tt, y[0], y[1], fx)], t, [self.x, self.v], dt)

    def tank_acceleration(self, t, out):
        return self._acc(t, self.x, self.v, out[0]), 0.0

    def sample(self, t, out):
        return {"q": self.x, "X": self.x, "Xd": self.v, "exc": self.force(t)}


class Pendulum:
    """Pendulum TMD, eq. 6.6 (small_angle=False) or 6.33 (tld_cosim::PendulumTmd)."""

    def __init__(self, m, lp, zeta, small_angle=False, base=None, theta=0.0, thetad=0.0, g=9.81):
        self.m, self.lp, self.zeta, self.small, self.g = m, lp, zeta, small_angle, g
        self.base = base
        self.th, self.thd = theta, thetad

    def _ag(self, t):
        return self.base.acc(t) if self.base else 0.0

    def theta_dd(self, t, th, thd, fx, fz):
        w = math.sqrt(self.g / self.lp)
        ag = self._ag(t)
        mlp = self.m * self.lp
        if not self.small:
            s, c = math.sin(th), math.cos(th)
            return -ag / self.lp * c + (fx * c + fz * s) / mlp - 2.0 * self.zeta * w * thd * c - w * w * s
        return -ag / self.lp + (fx + fz * th) / mlp - 2.0 * self.zeta * w * thd - w * w * th

    def step(self, t, dt, out):
        fx, fz = out[0], out[1]
        self.th, self.thd = rk_gill_step(lambda tt, y: [y[1], self.theta_dd(tt, y[0], y[1], fx, fz)], t,
                                         [self.th, self.thd], dt)

    def tank_acceleration(self, t, out):
        thdd = self.theta_dd(t, self.th, self.thd, out[0], out[1])
        ag, th, thd, lp = self._ag(t), self.th, self.thd, self.lp
        if not self.small:
            s, c = math.sin(th), math.cos(th)
            return ag + thdd * lp * c - thd * thd * lp * s, thdd * lp * s + thd * thd * lp * c
        return ag + thdd * lp, 0.0

    def sample(self, t, out):
        x = self.lp * (math.sin(self.th) if not self.small else self.th)
        return {"q": self.th, "X": x, "Xd": None, "exc": self.base.disp(t) if self.base else 0.0}


class RigidTld:
    """Rigid liquid: Fx = -m_w ax, Fz = -m_w (g + az) (tld_cosim::RigidMassTld)."""

    def __init__(self, m_w, g=9.81):
        self.m_w, self.g = m_w, g

    def initial_output(self):
        return 0.0, -self.m_w * self.g, (0.0, 0.0, 0.0)

    def step(self, dt, ax, az):
        return -self.m_w * ax, -self.m_w * (self.g + az), (0.0, 0.0, 0.0)


class FmuTld:
    """TLD backed by an instantiated, initialised FMPy FMU2Slave of TunedLiquidDamper.fmu.

    ``refs`` maps the variable names ax, az, Fx, Fz, eta_left, eta_center, eta_right to value references.
    """

    def __init__(self, fmu, refs, t0=0.0):
        self.fmu, self.r, self.t = fmu, refs, t0

    def _out(self):
        fx, fz, el, ec, er = self.fmu.getReal([self.r[k] for k in ("Fx", "Fz", "eta_left", "eta_center", "eta_right")])
        return fx, fz, (el, ec, er)

    def initial_output(self):
        return self._out()

    def step(self, dt, ax, az):
        self.fmu.setReal([self.r["ax"], self.r["az"]], [ax, az])
        self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=dt)
        self.t += dt
        return self._out()


def run(structure, tld, dt, duration, record_every=1, progress=None):
    """Staggered co-simulation as tld_cosim::master::CoSimulation::run_until; returns a dict of columns."""
    cols = {k: [] for k in ("t", "q", "X", "ax", "az", "exc", "Fx", "Fz", "eta_left", "eta_center", "eta_right")}

    def rec(t, s, ax, az, out):
        cols["t"].append(t)
        cols["q"].append(s["q"])
        cols["X"].append(s["X"])
        cols["ax"].append(ax)
        cols["az"].append(az)
        cols["exc"].append(s["exc"])
        cols["Fx"].append(out[0])
        cols["Fz"].append(out[1])
        for k, v in zip(("eta_left", "eta_center", "eta_right"), out[2]):
            cols[k].append(v)

    held = tld.initial_output()
    if record_every > 0:
        ax, az = structure.tank_acceleration(0.0, held)
        rec(0.0, structure.sample(0.0, held), ax, az, held)
    n_end = math.ceil(duration / dt - 1e-9)
    t = 0.0
    for n in range(1, n_end + 1):
        structure.step(t, dt, held)
        t_new = n * dt
        ax, az = structure.tank_acceleration(t_new, held)
        out = tld.step(dt, ax, az)
        if record_every > 0 and n % record_every == 0:
            rec(t_new, structure.sample(t_new, held), ax, az, out)
        t, held = t_new, out
        if progress:
            progress(t)
    return {k: np.asarray(v) for k, v in cols.items()}
