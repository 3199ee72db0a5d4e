#!/usr/bin/env python3
"""SDOF-TLD under band-limited white noise through the TunedLiquidDamper FMU in FMPy (thesis chapter 3;
validation V7 in docs/validation.md): the Python twin of examples/sdof_random.rs and `tld demo`.

The 'Random' structure of Table 3.1 (Ms = 4480 kg, Cs = 31 N s/m, Ks = 55 100 N/m) carries the T3 TLD (FMU
defaults, screens at 0.4 L and 0.6 L) under sigma_F = 165 N white noise on 0.2-1.2 Hz. The staggered master is
tld_studies.master (pip install ./python; same numbers as the Rust master). Prints RMS/peak X and acceleration, the
analytic bare-structure RMS, zeta_eff (eq. 5.11); writes out/sdof_random_py/history.csv.

    bash tests/python/run.sh          # once: creates .venv with FMPy, numpy and tld_studies
    .venv/bin/python examples/sdof_random.py --duration 60 --preset draft
"""

import argparse
import math
import pathlib
import subprocess
import time

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from tld_studies import excitation, master, structure

ROOT = pathlib.Path(__file__).resolve().parents[1]

DEFAULT_FMU = ROOT / "target" / "fmu" / "TunedLiquidDamper.fmu"
PRESET_DT = {"draft": 1e-3, "standard": 5e-4, "fine": 5e-4}


def bare_rms(ms, cs, ks, s0, f_lo, f_hi, n=200001):
    """Analytic RMS displacement/acceleration of the bare SDOF under a flat force PSD s0 (N^2/Hz) (eq. 5.11's sigma_x)."""
    f = np.linspace(f_lo, f_hi, n)
    w = 2 * np.pi * f
    h2 = 1.0 / ((ks - ms * w**2) ** 2 + (cs * w) ** 2)
    return math.sqrt(s0 * np.trapezoid(h2, f)), math.sqrt(s0 * np.trapezoid(w**4 * h2, f))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--fmu", default=str(DEFAULT_FMU))
    p.add_argument("--duration", type=float, default=60.0, help="simulated s")
    p.add_argument("--preset", default="draft", choices=list(PRESET_DT))
    p.add_argument("--sigma", type=float, default=165.0, help="force RMS (N)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--skip", type=float, default=None, help="s skipped by the statistics (default 20 %%)")
    p.add_argument("--out", default=str(ROOT / "out" / "sdof_random_py"))
    a = p.parse_args()
    fmu = pathlib.Path(a.fmu)
    if not fmu.exists():
        subprocess.run(["cargo", "run", "--release", "-q", "--", "fmu"], cwd=ROOT, check=True)
    ms, cs, ks = 4480.0, 31.0, 55100.0
    dt = PRESET_DT[a.preset]
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu)), modelIdentifier=md.coSimulation.modelIdentifier, instanceName="sdof")
    s.instantiate()
    s.setString([vr["preset"]], [a.preset])
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    noise = excitation.BandLimitedNoise(0.2, 1.2, a.sigma, 4096.0, 50.0, a.seed)
    every = round(0.01 / dt)
    t0 = time.time()
    r = master.run(structure.Sdof(ms, cs, ks, force=noise), master.FmuTld(s, vr), dt, a.duration, record_every=every)
    wall = time.time() - t0
    s.terminate()
    s.freeInstance()
    skip = a.skip if a.skip is not None else 0.2 * a.duration
    k = r["t"] >= skip
    sx, sa = math.sqrt(np.mean(r["X"][k] ** 2)), math.sqrt(np.mean(r["ax"][k] ** 2))
    bx, ba = bare_rms(ms, cs, ks, noise.psd_level(), 0.2, 1.2)
    zeta_s = cs / (2 * math.sqrt(ks * ms))
    print(f"{a.duration} s simulated (preset {a.preset}, step {dt} s) in {wall:.1f} s wall = {wall / a.duration:.2f} wall-s/s")
    print(f"RMS X {sx:.4e} m (bare analytic {bx:.4e}), peak X {np.max(np.abs(r['X'][k])):.4e} m")
    print(f"RMS a {sa:.4e} m/s2 (bare analytic {ba:.4e}), peak a {np.max(np.abs(r['ax'][k])):.4e} m/s2")
    print(f"zeta_eff (eq. 5.11) = {100 * zeta_s * (bx / sx) ** 2:.2f} %  (zeta_s = {100 * zeta_s:.3f} %)")
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    cols = ["t", "X", "ax", "exc", "Fx", "Fz", "eta_left", "eta_center", "eta_right"]
    hdr = "t [s],X [m],ax [m/s2],F_ext [N],Fx [N],Fz [N],eta_left [m],eta_center [m],eta_right [m]"
    np.savetxt(out / "history.csv", np.column_stack([r[c] for c in cols]), delimiter=",", header=hdr, comments="", fmt="%.9e")
    print(f"wrote {out / 'history.csv'}")


if __name__ == "__main__":
    main()
