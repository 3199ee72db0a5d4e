"""Structure models of the staggered master, operation for operation as the Rust crate's
``tld_cosim::structure`` (and so the same numbers, tested against it):

* :func:`rk_gill_step` — fourth-order Runge–Kutta–Gill (thesis §3.3, §5.2, §6.2.3);
* :class:`Sdof` — ``Ms Xdd + Cs Xd + Ks X = F_ext(t) + Fx`` (thesis eq. 5.9);
* :class:`Pendulum` — base-excited pendulum TMD carrying the tank, eq. 6.6 without the
  small-angle simplification (tank inputs of eq. 6.9, vertical motion included) or eq. 6.33.

Sign convention: ``Fx`` is the liquid's force on the tank (a rigid liquid gives ``Fx = -m_w ax``).
:func:`build` makes a structure from the ``[structure]`` / ``[excitation]`` tables of
``tld cosim`` (the same schema).
"""

import math

from . import excitation

SQ = math.sqrt(0.5)
"""1/√2 as Rust's ``FRAC_1_SQRT_2`` to the last bit (``1 / math.sqrt(2.0)`` is one ulp lower)."""


def rk_gill_step(f, t, y, h):
    """One Runge–Kutta–Gill step of ``y' = f(t, y)`` from ``t`` to ``t + h`` (``y`` a list)."""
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


class Sdof:
    """Single-degree-of-freedom structure ``Ms Xdd + Cs Xd + Ks X = F_ext(t) + Fx`` (eq. 5.9), the
    tank at its modal coordinate. ``force`` is ``F_ext(t)`` in N."""

    excitation_label = "F_ext"

    def __init__(self, ms, cs, ks, force=None, x=0.0, v=0.0):
        self.ms, self.cs, self.ks = ms, cs, ks
        self.force = force or excitation.zero_force
        self.x, self.v = x, v

    @property
    def zeta(self):
        """Damping ratio ``Cs / (2 sqrt(Ks Ms))``."""
        return self.cs / (2.0 * math.sqrt(self.ks * self.ms))

    def _acc(self, t, x, v, fx):
        return (self.force(t) + fx - self.cs * v - self.ks * x) / self.ms

    def step(self, t, dt, out):
        """Advance from ``t`` to ``t + dt`` with the TLD outputs ``out`` held."""
        fx = out[0]
        self.x, self.v = rk_gill_step(lambda tt, y: [y[1], self._acc(tt, y[0], y[1], fx)], t, [self.x, self.v], dt)

    def tank_acceleration(self, t, out):
        """Absolute tank acceleration ``(ax, az)`` at ``t`` with ``out`` held."""
        return self._acc(t, self.x, self.v, out[0]), 0.0

    def sample(self, t, out):
        """``(q, qd, X, Xd, Z, excitation, excitation_acc)`` at ``t``."""
        return self.x, self.v, self.x, self.v, 0.0, self.force(t), 0.0


class Pendulum:
    """Pendulum TMD of mass ``m`` (without the liquid: it acts through Fx, Fz) and length ``lp``
    on a moving base (eq. 6.6, or eq. 6.33 with ``small_angle``)::

        θdd = −(Xg_dd/Lp) cos θ + (Fx cos θ + Fz sin θ)/(m Lp) − 2 ζ ω θd cos θ − ω² sin θ,  ω² = g/Lp

    tank inputs ``ax = Xg_dd + θdd Lp cos θ − θd² Lp sin θ``, ``az = θdd Lp sin θ + θd² Lp cos θ``."""

    excitation_label = "Xg"

    def __init__(self, m, lp, zeta, small_angle=False, base=None, theta=0.0, thetad=0.0, g=9.81):
        self.m, self.lp, self.zeta, self.small, self.g = m, lp, zeta, small_angle, g
        self.base = base or excitation.FixedBase()
        self.th, self.thd = theta, thetad

    def theta_dd(self, t, th, thd, fx, fz):
        """Angular acceleration at ``t`` for the state ``(th, thd)`` with the TLD forces held."""
        w = math.sqrt(self.g / self.lp)
        ag = self.base.acc(t)
        mlp = self.m * self.lp
        if not self.small:
            s, c = math.sin(th), math.cos(th)
            return -ag / self.lp * c + (fx * c + fz * s) / mlp - 2.0 * self.zeta * w * thd * c - w * w * s
        return -ag / self.lp + (fx + fz * th) / mlp - 2.0 * self.zeta * w * thd - w * w * th

    def step(self, t, dt, out):
        """Advance from ``t`` to ``t + dt`` with the TLD outputs ``out`` held."""
        fx, fz = out[0], out[1]
        self.th, self.thd = rk_gill_step(lambda tt, y: [y[1], self.theta_dd(tt, y[0], y[1], fx, fz)], t,
                                         [self.th, self.thd], dt)

    def tank_acceleration(self, t, out):
        """Absolute tank acceleration ``(ax, az)`` at ``t`` with ``out`` held (eq. 6.9)."""
        thdd = self.theta_dd(t, self.th, self.thd, out[0], out[1])
        ag, th, thd, lp = self.base.acc(t), self.th, self.thd, self.lp
        if not self.small:
            s, c = math.sin(th), math.cos(th)
            return ag + thdd * lp * c - thd * thd * lp * s, thdd * lp * s + thd * thd * lp * c
        return ag + thdd * lp, 0.0

    def sample(self, t, out):
        """``(q, qd, X, Xd, Z, excitation, excitation_acc)`` at ``t`` (eq. 6.8)."""
        if not self.small:
            s, c = math.sin(self.th), math.cos(self.th)
            x, xd, z = self.lp * s, self.lp * c * self.thd, self.lp * (1.0 - c)
        else:
            x, xd, z = self.lp * self.th, self.lp * self.thd, 0.0
        return self.th, self.thd, x, xd, z, self.base.disp(t), self.base.acc(t)


SDOF_FIELDS = ("kind", "ms", "cs", "ks", "x0", "v0")
PENDULUM_FIELDS = ("kind", "m", "lp", "f_hz", "zeta", "small_angle", "theta0", "g")


def build(structure, exc):
    """The structure of a ``[structure]`` table (kind ``sdof`` or ``pendulum``) excited by an
    ``[excitation]`` table; :class:`ValueError` naming every bad field."""
    kind = structure.get("kind")
    if kind == "sdof":
        unknown = [k for k in structure if k not in SDOF_FIELDS]
        problems = [f"structure.{k}: unknown field for kind 'sdof'" for k in unknown]
        problems += [f"structure.{k}: missing" for k in ("ms", "cs", "ks") if k not in structure]
        if not problems:
            ms, cs, ks = structure["ms"], structure["cs"], structure["ks"]
            if not ms > 0.0:
                problems.append(f"structure.ms: must be > 0 (got {ms})")
            if not ks > 0.0:
                problems.append(f"structure.ks: must be > 0 (got {ks})")
            if not cs >= 0.0:
                problems.append(f"structure.cs: must be >= 0 (got {cs})")
        if problems:
            raise ValueError("; ".join(problems))
        return Sdof(structure["ms"], structure["cs"], structure["ks"], force=excitation.force_of(exc),
                    x=structure.get("x0", 0.0), v=structure.get("v0", 0.0))
    if kind == "pendulum":
        unknown = [k for k in structure if k not in PENDULUM_FIELDS]
        problems = [f"structure.{k}: unknown field for kind 'pendulum'" for k in unknown]
        g = structure.get("g", 9.81)
        if "lp" in structure:
            lp = structure["lp"]
        elif "f_hz" in structure:
            w = 2.0 * math.pi * structure["f_hz"]
            lp = g / (w * w)
        else:
            lp = None
            problems.append("structure.lp: missing (or give structure.f_hz)")
        if "m" not in structure:
            problems.append("structure.m: missing")
        elif not structure["m"] > 0.0:
            problems.append(f"structure.m: must be > 0 (got {structure['m']})")
        if lp is not None and not lp > 0.0:
            problems.append(f"structure.lp: must be > 0 (got {lp})")
        if problems:
            raise ValueError("; ".join(problems))
        return Pendulum(structure["m"], lp, structure.get("zeta", 0.0), small_angle=structure.get("small_angle", False),
                        base=excitation.base_of(exc), theta=structure.get("theta0", 0.0), g=g)
    raise ValueError(f"structure.kind: '{kind}' unknown (sdof or pendulum)")
