"""Rust master (tld cosim, src/fmu_host.rs importer) vs the Python FMPy master (tld_studies.master)
through the same TunedLiquidDamper.fmu on the same inputs: they agree to 1e-9 relative.

SDOF 'Random' structure (thesis Table 3.1) + T3 TLD (dp = 14 mm, dt = 1 ms: coarse on purpose) released from
X0 = 30 mm (free vibration damped by the TLD), 4 s at a 1 ms communication step, compared at every 10th point (the
CSV holds 10 significant digits).

Why not the band-limited noise: numpy's and rustfft's inverse FFTs round differently (1e-16 relative), and the SPH
tank amplifies ulp-level input differences (discrete events: neighbour-list rebuilds, the free-surface threshold)
to ~1e-7 in Fx within 0.15 s (measured). With free vibration both masters feed the FMU bit-identical inputs: the
RK-Gill arithmetic is the same operation for operation (the Python port's 1/sqrt(2) matches Rust's FRAC_1_SQRT_2).
"""

import pathlib
import subprocess

import numpy as np
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

from tld_studies import master, structure

ROOT = pathlib.Path(__file__).resolve().parents[2]

SCENE = """
duration = {duration}
comm_step = {dt}
record_dt = {record_dt}
skip = 0.0
out = "{out}"
fmu = "{fmu}"
[structure]
kind = "sdof"
ms = 4480.0
cs = 31.0
ks = 55100.0
x0 = 0.03
[excitation]
kind = "none"
[tld]
dp = 0.014
dt = 0.001
"""


def rel_err(a, b):
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)


def test_rust_and_python_masters_agree_through_the_fmu(fmu_path, unzipdir, tmp_path):
    duration, dt, record_dt = 4.0, 1e-3, 0.01
    out = tmp_path / "rust"
    scene = tmp_path / "parity.toml"
    scene.write_text(SCENE.format(duration=duration, dt=dt, record_dt=record_dt, out=out, fmu=fmu_path))
    subprocess.run(["cargo", "run", "--release", "-q", "--bin", "tld", "--", "cosim", str(scene)], cwd=ROOT, check=True)
    r = np.genfromtxt(out / "history.csv", delimiter=",", names=True)

    md = read_model_description(fmu_path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="parity")
    s.instantiate(loggingOn=False)
    s.setReal([vr["dp"], vr["dt"]], [0.014, 0.001])
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    p = master.run(structure.Sdof(4480.0, 31.0, 55100.0, x=0.03), master.FmuTld(s, vr), dt, duration,
                   record_every=round(record_dt / dt))
    s.terminate()
    s.freeInstance()

    assert len(p["t"]) == len(r["t_s"])
    errs = {
        "t": rel_err(p["t"], r["t_s"]),
        "X": rel_err(p["X"], r["X_m"]),
        "ax": rel_err(p["ax"], r["ax_ms2"]),
        "Fx": rel_err(p["Fx"], r["Fx_N"]),
        "Fz": rel_err(p["Fz"], r["Fz_N"]),
        "eta_left": rel_err(p["eta_left"], r["eta_left_m"]),
    }
    print("max relative difference Rust vs Python master:", {k: f"{v:.2e}" for k, v in errs.items()})
    bad = {k: v for k, v in errs.items() if not v < 1e-9}
    assert not bad, bad
