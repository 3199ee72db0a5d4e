"""The FMU in OMSimulator (OpenModelica's co-simulation engine), a second real FMI host.

OMSimulator steps `t += h` and clips the last step at the stop time (stop 5 s at h = 0.01: a last
step of ~6e-14 s), and it builds its algebraic loops from the ModelStructure's declared direct
feedthrough. Each run is a subprocess (the engine's library stays out of the pytest process).
The engine is the install folder named by $OMSIMULATOR_HOME (its `python/` package needs lxml),
or the default folder of `OMS` below; the tests are skipped where it is absent.
"""

import json
import os
import pathlib
import re
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from conftest import COARSE

ROOT = pathlib.Path(__file__).resolve().parents[2]
OMS = pathlib.Path(os.environ.get("OMSIMULATOR_HOME") or ROOT.parent / "shared" / "tools" / "omsimulator")
WEIGHT = 1000 * 9.81 * 0.119 * 0.966 * 0.966  # rho g h L b of the T3 tank (N)

pytestmark = pytest.mark.skipif(not (OMS / "python" / "OMSimulator").is_dir(), reason=f"OMSimulator not found at {OMS}")


def oms(script, cwd):
    """Run `script` with OMSimulator's Python package importable; its output (the engine logs
    to both streams)."""
    env = dict(os.environ, PYTHONPATH=str(OMS / "python"))
    r = subprocess.run([sys.executable, "-c", script], cwd=cwd, env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout + r.stderr


ALONE = """
import json
from OMSimulator import SSP, CRef
model = SSP()
model.addResource('TunedLiquidDamper.fmu', new_name='resources/TunedLiquidDamper.fmu')
model.addComponent(CRef('default', 'TLD'), 'resources/TunedLiquidDamper.fmu')
im = model.instantiate()
im.setResultFile('alone.csv')
im.setStopTime({stop})
im.setFixedStepSize({step})
for k, v in {params!r}.items():
    im.setValue(CRef('default', 'TLD', k), v)
im.initialize()
im.simulate()
print('RESULT ' + json.dumps({{n: im.getValue(CRef('default', 'TLD', n)) for n in {names!r}}}), flush=True)
im.terminate()
im.delete()
"""
OUTPUTS = ["Fx", "Fz", "eta_left", "eta_center", "eta_right", "fluid_inside"]


def alone(stop, step, params, names=OUTPUTS):
    """The script that runs the FMU alone in OMSimulator to `stop` in steps `step` with the
    parameters `params` set, printing `RESULT` and the JSON of the `names` at the stop time."""
    return ALONE.format(stop=stop, step=step, params=params, names=names)


def test_the_fmu_alone_ends_at_rest_in_omsimulator(fmu_path, tmp_path):
    """Stop 5 s at h = 0.01 (the clipped last step is ~6e-14 s): the values at the stop time are
    those of the liquid at rest, Fz the weight within 2 %."""
    shutil.copy(fmu_path, tmp_path / "TunedLiquidDamper.fmu")
    out = oms(alone(5.0, 0.01, COARSE), tmp_path)
    final = json.loads(out.split("RESULT ", 1)[1].splitlines()[0])
    res = np.genfromtxt(tmp_path / "alone.csv", delimiter=",", names=True)
    assert res["time"][-1] == pytest.approx(5.0)
    # the master's arithmetic (its result file rounds the times to 12 digits)
    t, last_step = 0.0, None
    while t < 5.0:
        last_step = min(0.01, 5.0 - t)
        t += last_step
    print(f"last step {last_step:.3g} s, at stop: {final}")
    assert 0.0 < last_step < 1e-12
    assert final["Fz"] == pytest.approx(-WEIGHT, rel=0.02)
    assert abs(final["Fx"]) < 0.01 * WEIGHT
    assert max(abs(final[k]) for k in ("eta_left", "eta_center", "eta_right")) < COARSE["dp"]
    assert final["fluid_inside"] == 1.0


LOOP = """
from OMSimulator import Capi
Capi.setLoggingLevel(1)
print('model', Capi.newModel('m'), flush=True)
Capi.addSystem('m.root', 1)  # a weakly coupled (co-simulation) system
for c in 'AB':
    Capi.addSubModel('m.root.' + c, 'Feedback.fmu')
for a, b in (('A', 'B'), ('B', 'A')):
    status = Capi.addConnection('m.root.%s.Fx' % a, 'm.root.%s.ax' % b)
    print('connection', a, b, status, flush=True)
Capi.setResultFile('m', 'loop.csv')
Capi.setStopTime('m', 0.03)
Capi.setFixedStepSize('m.root', 0.01)
Capi.instantiate('m')
for c in 'AB':
    Capi.setReal('m.root.%s.dp' % c, {dp})
    Capi.setReal('m.root.%s.dt' % c, {dt})
print('initialize', Capi.initialize('m'), flush=True)
print('simulate', Capi.simulate('m'), flush=True)
Capi.terminate('m')
Capi.delete('m')
"""


def feedback_variant(fmu_path, dst):
    """The same FMU (binary, GUID) with Fx declared in m/s2, so that OMSimulator accepts the
    connection Fx -> ax of two instances: a feedback loop through both."""
    with zipfile.ZipFile(fmu_path) as zi, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zo:
        for item in zi.infolist():
            data = zi.read(item.filename)
            if item.filename == "modelDescription.xml":
                text, n = re.subn(r'(name="Fx"[^>]*>\s*<Real unit=")N(")', r"\1m/s2\2", data.decode())
                assert n == 1
                data = text.encode()
            zo.writestr(item, data)


def test_a_feedback_loop_through_two_instances_is_no_algebraic_loop(fmu_path, tmp_path):
    """A.Fx -> B.ax and B.Fx -> A.ax: with no direct feedthrough declared OMSimulator sees no
    algebraic loop (it reported `Alg. loop (size 2/4)` and iterated it every step when Fx, Fz
    were declared to depend on ax, az)."""
    feedback_variant(fmu_path, tmp_path / "Feedback.fmu")
    out = oms(LOOP.format(**COARSE), tmp_path)
    print(out)
    assert out.count("Status.ok") >= 4, out
    assert "Alg. loop" not in out


def test_a_deep_tank_with_the_default_dt_runs_in_omsimulator(fmu_path, tmp_path):
    """The host sets the tank (h = 1.2 m, dp = 10 mm), not dt: the default 5e-4 s is above the
    stable step 0.1 h / sqrt(g h) = 0.408 ms, so the FMU steps 4.0e-4 s (docs/fmu.md, "Parameter
    precedence") and OMSimulator initialises and runs it; Fz is the weight."""
    shutil.copy(fmu_path, tmp_path / "TunedLiquidDamper.fmu")
    out = oms(alone(0.05, 0.01, {"L": 0.2, "h": 1.2, "H": 1.5, "dp": 0.01}, ["dt", "Fz", "fluid_inside"]), tmp_path)
    final = json.loads(out.split("RESULT ", 1)[1].splitlines()[0])
    assert final["dt"] == 4.0e-4
    assert final["fluid_inside"] == 1.0
    assert final["Fz"] == pytest.approx(-1000 * 9.81 * 1.2 * 0.2 * 0.966, rel=0.02)
