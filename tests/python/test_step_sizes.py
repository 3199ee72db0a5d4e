"""How the host cuts time must not change the liquid (docs/fmu.md, "Communication step size").

The SPH advances on its own grid of internal steps dt: communication steps shorter than dt, not a
multiple of it, or irregular, advance the same liquid as regular steps; the outputs are those of
the last completed internal step (no direct feedthrough); a state saved inside an internal step
replays bit for bit; a doStep beyond the work bound of one doStep is refused at once.
Draft preset (dp = 10 mm, dt = 1 ms) unless said otherwise.
"""

import math
import random
import time

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from conftest import COARSE
from tld_studies import master
from tld_studies.structure import Sdof

OUTPUTS = ["Fx", "Fz", "eta_left", "eta_center", "eta_right"]
WEIGHT = 1000 * 9.81 * 0.119 * 0.966 * 0.966  # rho g h L b of the T3 tank (N)
L, DEPTH, G = 0.966, 0.119, 9.81
F1 = math.sqrt(math.pi * G / L * math.tanh(math.pi * DEPTH / L)) / (2 * math.pi)  # first sloshing mode (Hz)


def draft(make_slave, vr, name, reals=None):
    s = make_slave(name)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setString([vr["preset"]], ["draft"])
    if reals:
        s.setReal([vr[k] for k in reals], list(reals.values()))
    s.exitInitializationMode()
    return s


def resonant(t):
    return 0.5 * math.sin(2 * math.pi * F1 * t)


def run(s, vr, steps, t=0.0, ax=resonant):
    """doStep through `steps` from t with ax held at its value at each communication point;
    returns the communication times and the outputs after every step."""
    times, rec = [], []
    for h in steps:
        s.setReal([vr["ax"]], [ax(t)])
        s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
        times.append(t)
        rec.append(s.getReal([vr[n] for n in OUTPUTS]))
    return np.array(times), np.array(rec)


def irregular_steps(stop, seed):
    """Seeded log-uniform steps between 1e-9 s and 23 ms covering [0, stop] (last one clipped)."""
    rng = random.Random(seed)
    lo, hi = math.log(1e-9), math.log(0.023)
    t, steps = 0.0, []
    while t < stop:
        h = min(math.exp(rng.uniform(lo, hi)), stop - t)
        steps.append(h)
        t += h
    return steps


def held_at(times, values, grid):
    """The held output at each grid time: the last sample at or before it."""
    idx = np.searchsorted(times, grid + 1e-12, side="right") - 1
    return values[idx]


def test_irregular_steps_advance_the_same_liquid_as_regular_steps(make_slave, vr):
    """4 s at resonance (0.5 m/s2 at f1): regular 10 ms steps vs a seeded irregular sequence of
    1e-9 s ... 23 ms steps. RMS Fx and eta over the last 3 s within 5 %, mean Fz within 1 %, no
    sample out of family."""
    tr, reg = run(draft(make_slave, vr, "regular"), vr, [0.01] * 400)
    steps = irregular_steps(4.0, seed=7)
    ti, irr = run(draft(make_slave, vr, "irregular"), vr, steps)
    fx_max = np.abs(reg[:, 0]).max()
    dfz_max = np.abs(reg[:, 1] + WEIGHT).max()
    eta_max = np.abs(reg[:, 2:]).max()
    assert np.abs(irr[:, 0]).max() < 1.5 * fx_max, "Fx out of family"
    assert np.abs(irr[:, 1] + WEIGHT).max() < 1.5 * dfz_max, "Fz out of family"
    assert np.abs(irr[:, 2:]).max() < 1.5 * eta_max, "eta out of family"
    grid = np.arange(100, 400) * 0.01
    r, i = held_at(tr, reg, grid), held_at(ti, irr, grid)
    rms = lambda v: float(np.sqrt(np.mean(v * v)))  # noqa: E731
    print(f"{len(steps)} irregular steps: RMS Fx {rms(i[:, 0]):.3f} vs {rms(r[:, 0]):.3f} N, "
          f"mean Fz {i[:, 1].mean():.2f} vs {r[:, 1].mean():.2f} N, "
          f"RMS eta_left {rms(i[:, 2]):.5f} vs {rms(r[:, 2]):.5f} m")
    assert rms(r[:, 0]) > 1.0, "the run must slosh"
    assert rms(i[:, 0]) == pytest.approx(rms(r[:, 0]), rel=0.05)
    assert i[:, 1].mean() == pytest.approx(r[:, 1].mean(), rel=0.01)
    for k in (2, 3, 4):
        assert rms(i[:, k]) == pytest.approx(rms(r[:, k]), rel=0.05), OUTPUTS[k]


@pytest.mark.parametrize("tiny", [1e-14, 1e-15, 1e-300])
def test_a_step_far_shorter_than_dt_leaves_the_liquid_at_rest(make_slave, vr, tiny):
    """After 0.2 s at rest one doStep of `tiny` seconds: Fz is still the weight within 2 %, and
    during the next 0.1 s of 10 ms steps."""
    s = draft(make_slave, vr, "tiny")
    run(s, vr, [0.01] * 20, ax=lambda t: 0.0)
    s.doStep(currentCommunicationPoint=0.2, communicationStepSize=tiny)
    fz = s.getReal([vr["Fz"]])[0]
    print(f"after a {tiny:g} s step: Fz = {fz:.1f} N (weight {WEIGHT:.1f} N)")
    assert fz == pytest.approx(-WEIGHT, rel=0.02)
    _, rec = run(s, vr, [0.01] * 10, t=0.2 + tiny, ax=lambda t: 0.0)
    assert np.abs(rec[:, 1] + WEIGHT).max() < 0.02 * WEIGHT


def test_no_direct_feedthrough_declared_or_computed(md, make_slave, vr):
    """ModelStructure declares no input dependency of any output, and ax, az set without a
    doStep leave Fx, Fz (and every output) unchanged."""
    deps = {u.variable.name: [d.name for d in u.dependencies] for u in md.outputs}
    assert set(deps) == {"Fx", "Fz", "eta_left", "eta_center", "eta_right", "fluid_inside"}
    assert all(d == [] for d in deps.values()), deps
    s = draft(make_slave, vr, "feedthrough")
    run(s, vr, [0.01] * 5)
    before = s.getReal([vr[n] for n in OUTPUTS])
    s.setReal([vr["ax"], vr["az"]], [3.0, -2.0])
    assert s.getReal([vr[n] for n in OUTPUTS]) == before


def test_a_state_saved_inside_an_internal_step_replays_bit_for_bit(make_slave, vr):
    """getFMUstate / serialize inside a pending internal step (the input integral and the grid
    position are part of the state): the restored instance continues to the same bits."""
    steps = irregular_steps(0.3, seed=11)
    cut = len(steps) // 2
    t_cut = sum(steps[:cut])
    assert abs(t_cut / 1e-3 - round(t_cut / 1e-3)) > 1e-3, "the cut must fall inside an internal step"
    a = draft(make_slave, vr, "a")
    run(a, vr, steps[:cut])
    st = a.getFMUstate()
    blob = a.serializeFMUstate(st)
    _, straight = run(a, vr, steps[cut:], t=t_cut)
    a.setFMUstate(st)
    _, again = run(a, vr, steps[cut:], t=t_cut)
    a.freeFMUstate(st)
    assert np.array_equal(straight, again)
    b = draft(make_slave, vr, "b")
    st_b = b.deSerializeFMUstate(blob)
    b.setFMUstate(st_b)
    _, restored = run(b, vr, steps[cut:], t=t_cut)
    b.freeFMUstate(st_b)
    assert np.array_equal(straight, restored)


def test_omsimulator_style_stepping_of_a_coupled_sdof_gives_a_clean_last_sample(make_slave, vr):
    """The SDOF structure of tests/python/test_cosim_parity.py with the TLD (draft), stepped as
    OMSimulator does: t += h, the last step clipped at the stop time (here ~6e-14 s). The last
    sample is in family with the run."""
    s = draft(make_slave, vr, "oms-style")
    structure, tld = Sdof(4480.0, 31.0, 55100.0, x=0.03), master.FmuTld(s, vr)
    h, stop = 0.01, 5.0
    held = tld.initial_output()
    t, last_h, rec = 0.0, None, []
    while t < stop:
        last_h = min(h, stop - t)
        structure.step(t, last_h, held)
        ax, az = structure.tank_acceleration(t + last_h, held)
        held = tld.step(last_h, ax, az)
        t += last_h
        rec.append((held[0], held[1], structure.x))
    rec = np.array(rec)
    print(f"last step {last_h:.3g} s: Fx = {rec[-1, 0]:.2f} N, Fz = {rec[-1, 1]:.2f} N, X = {rec[-1, 2]:.5f} m")
    assert last_h < 1e-12, "the clipped last step must be tiny for the test to mean anything"
    body = rec[-101:-1]  # the last second before the last step
    assert abs(rec[-1, 0]) <= 1.5 * np.abs(body[:, 0]).max()
    assert rec[-1, 1] == pytest.approx(-WEIGHT, rel=0.02)
    assert abs(rec[-1, 2]) <= 1.5 * np.abs(body[:, 2]).max()
    assert np.all(np.isfinite(rec))


def test_a_do_step_beyond_the_work_bound_is_refused_at_once(make_slave, vr):
    """dt = 1e-9 s: fmi2ExitInitializationMode warns with the cost scale; a 0.01 s doStep (1e7
    internal steps) returns fmi2Error at once naming communicationStepSize, dt and the bound,
    and shorter steps go on."""
    s = make_slave("tiny-dt", logging_on=True)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([vr["dp"], vr["dt"]], [COARSE["dp"], 1e-9])
    # from the lattice, to keep the test short (the default start would settle at the stable step)
    s.setString([vr["scene"]], ["[initial]\nsettle = 0.0\n"])
    s.exitInitializationMode()
    cost = [m for st, cat, m in s.log.messages if "cost scale" in m]
    assert cost and "internal steps" in cost[0] and "per simulated second" in cost[0], s.log.text()
    assert any(cat == "logStatusWarning" and "cost scale" in m for _, cat, m in s.log.messages)
    started = time.monotonic()
    with pytest.raises(FMICallException):
        s.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
    assert time.monotonic() - started < 1.0
    text = s.log.text()
    for needle in ["communicationStepSize = 0.01 s", "10000000 internal steps", "at most"]:
        assert needle in text, text
    s.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-7)
    assert s.getReal([vr["Fz"]])[0] == pytest.approx(-WEIGHT, rel=0.02)


def test_the_cost_scale_is_logged_at_initialization(make_slave, vr):
    s = make_slave("cost", logging_on=True)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([vr[k] for k in COARSE], list(COARSE.values()))
    s.exitInitializationMode()
    cost = [(cat, m) for _, cat, m in s.log.messages if "cost scale" in m]
    assert len(cost) == 1 and cost[0][0] == "logEvents", s.log.text()
    assert "1.0000e3 internal steps" in cost[0][1], cost
