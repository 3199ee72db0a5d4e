"""Explicit staggered structure–TLD co-simulation master, operation for operation as the Rust
crate's ``tld_cosim::master`` (same numbers for the same inputs: ``tests/python/test_master_parity.py``
against the Rust master with a rigid liquid, ``test_cosim_parity.py`` through the FMU).

One communication step ``t_n → t_{n+1}``:

1. the structure takes one Runge–Kutta–Gill step with the TLD outputs of ``t_n`` held;
2. the new absolute tank acceleration ``(ax, az)`` at ``t_{n+1}`` follows from the new state, the
   excitation at ``t_{n+1}`` and the held TLD force;
3. the TLD is stepped by ``dt`` with that acceleration held and returns the outputs for the next step.

A TLD is any object with ``initial_output()`` and ``step(dt, ax, az)``, both returning
``(Fx, Fz, eta_left, eta_center, eta_right)``: :class:`FmuTld` wraps an FMPy ``FMU2Slave`` of
TunedLiquidDamper.fmu, :class:`RigidTld` is a liquid moving with the tank.
"""

import ctypes
import math

import numpy as np
from fmpy.fmi2 import fmi2True

COLUMNS = ("t", "q", "qd", "X", "Xd", "Z", "ax", "az", "exc", "exc_acc",
           "Fx", "Fz", "eta_left", "eta_center", "eta_right")
"""Recorded columns: time (s); structure coordinate and rate (SDOF m, m/s; pendulum rad, rad/s);
tank displacement X, velocity Xd and vertical displacement Z (m, m/s); absolute tank acceleration fed
to the TLD (m/s²); excitation (SDOF force N, pendulum base displacement m) and base acceleration
(m/s²); TLD forces (N) and wave heights at 0.05 L, 0.5 L, 0.95 L (m)."""

TLD_OUTPUTS = ("Fx", "Fz", "eta_left", "eta_center", "eta_right")


class Diverged(RuntimeError):
    """The co-simulation produced a non-finite tank acceleration (a blow-up)."""


class TldStepFailed(RuntimeError):
    """The TLD refused a step (e.g. the FMU returned fmi2Error)."""


class RigidTld:
    """Rigid liquid of mass ``m_w``: ``Fx = -m_w ax``, ``Fz = -m_w (g + az)``, no waves."""

    def __init__(self, m_w, g=9.81):
        self.m_w, self.g = m_w, g

    def initial_output(self):
        return 0.0, -self.m_w * self.g, 0.0, 0.0, 0.0

    def step(self, dt, ax, az):
        return -self.m_w * ax, -self.m_w * (self.g + az), 0.0, 0.0, 0.0


class FmuTld:
    """TLD backed by an initialised FMPy ``FMU2Slave`` of TunedLiquidDamper.fmu; ``vr`` maps the
    variable names (ax, az, Fx, Fz, eta_*) to value references. Every step sets ``ax, az``, calls
    ``fmi2DoStep`` and reads the five outputs in one ``fmi2GetReal`` through FMPy's bound FMI
    functions with preallocated arrays (the per-step host cost stays small against the SPH step)."""

    def __init__(self, slave, vr, t0=0.0):
        self.slave, self.t = slave, t0
        self._in_vr = (ctypes.c_uint * 2)(vr["ax"], vr["az"])
        self._in = (ctypes.c_double * 2)()
        self._out_vr = (ctypes.c_uint * 5)(*[vr[k] for k in TLD_OUTPUTS])
        self._out = (ctypes.c_double * 5)()

    def _read(self):
        self.slave.fmi2GetReal(self.slave.component, self._out_vr, 5, self._out)
        return tuple(self._out)

    def initial_output(self):
        return self._read()

    def step(self, dt, ax, az):
        self._in[0], self._in[1] = ax, az
        s = self.slave
        s.fmi2SetReal(s.component, self._in_vr, 2, self._in)
        s.fmi2DoStep(s.component, self.t, dt, fmi2True)
        self.t += dt
        return self._read()


def steps_for(duration, dt):
    """Number of communication steps to reach ``duration`` (as ``CoSimulation::run_until``)."""
    return math.ceil(duration / dt - 1e-9)


def run(structure, tld, dt, duration, record_every=1, progress=None, progress_every=1000):
    """Co-simulate ``structure`` + ``tld`` for ``duration`` s at communication step ``dt``,
    recording ``t = 0`` and every ``record_every``-th step (0: nothing). Returns a dict of numpy
    columns (:data:`COLUMNS`). ``progress(t)`` is called every ``progress_every`` steps.

    Raises :class:`Diverged` on a non-finite acceleration and :class:`TldStepFailed` when the TLD
    refuses a step; both name the time."""
    n_end = steps_for(duration, dt)
    n_rec = (1 + n_end // record_every) if record_every > 0 else 0
    rec = np.empty((n_rec, len(COLUMNS)))
    row = 0

    def record(t, s, ax, az, out):
        nonlocal row
        rec[row, 0] = t
        rec[row, 1:6] = s[:5]
        rec[row, 6], rec[row, 7] = ax, az
        rec[row, 8:10] = s[5:]
        rec[row, 10:15] = out
        row += 1

    held = tld.initial_output()
    if record_every > 0:
        ax, az = structure.tank_acceleration(0.0, held)
        record(0.0, structure.sample(0.0, held), ax, az, held)
    t = 0.0
    for n in range(1, n_end + 1):
        structure.step(t, dt, held)
        t_new = n * dt
        ax, az = structure.tank_acceleration(t_new, held)
        if not (math.isfinite(ax) and math.isfinite(az)):
            raise Diverged(f"structure diverged at t = {t_new}: ax = {ax}, az = {az}")
        try:
            out = tld.step(dt, ax, az)
        except Exception as e:
            raise TldStepFailed(f"TLD step failed at t = {t_new}: {e}") from e
        if record_every > 0 and n % record_every == 0:
            record(t_new, structure.sample(t_new, held), ax, az, out)
        t, held = t_new, out
        if progress is not None and n % progress_every == 0:
            progress(t)
    return {k: rec[:row, i] for i, k in enumerate(COLUMNS)}
