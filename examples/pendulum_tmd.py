#!/usr/bin/env python3
"""Pendulum TMD-TLD on a shake table through the TunedLiquidDamper FMU in FMPy (thesis chapter 6, Table 6.1;
validation V8 in docs/validation.md): the Python twin of examples/pendulum_tmd.rs.

Table 6.1 System 2: total mass 1251 kg (the pendulum mass excludes the water, which acts through Fz), tank
0.889 m x 0.785 m, depth 113 mm, f_TMD = 0.60 Hz, zeta_TMD = 0.43 %, damping elements at 25/50/75 % of L.
Damping-element loss coefficient (Love & Haskett's value is not in the thesis): --cl, default 0.166 = flat-plate
Cd 2.0 x blocked fraction 65 mm / 785 mm (an assumption). Full pendulum (eq. 6.6, az active) vs small-angle
(eq. 6.33) at each frequency ratio beta; prints steady-state amplitudes and the small-angle / full wave-height ratio.

    .venv/bin/python examples/pendulum_tmd.py --x0 0.005 --seconds 40 --betas 0.9 1.0 1.1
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


def amplitude(t, x, period, last):
    """Half the mean per-cycle peak-to-peak over the last `last` full cycles."""
    n = int(t[-1] // period)
    pp = []
    for c in range(max(n - last, 0), n):
        k = (t >= c * period) & (t < (c + 1) * period)
        if k.any():
            pp.append(x[k].max() - x[k].min())
    return 0.5 * float(np.mean(pp)) if pp else float("nan")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--fmu", default=str(DEFAULT_FMU))
    p.add_argument("--x0", type=float, default=0.005, help="base amplitude (m)")
    p.add_argument("--seconds", type=float, default=40.0, help="simulated s per point")
    p.add_argument("--betas", type=float, nargs="+", default=[0.8, 0.9, 1.0, 1.1, 1.2])
    p.add_argument("--cl", type=float, default=0.166, help="damping-element loss coefficient")
    p.add_argument("--preset", default="draft")
    a = p.parse_args()
    fmu = pathlib.Path(a.fmu)
    if not fmu.exists():
        subprocess.run(["cargo", "run", "--release", "-q", "--", "fmu"], cwd=ROOT, check=True)
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unz = extract(str(fmu))
    f_tmd, zeta, L, b, h = 0.60, 0.0043, 0.889, 0.785, 0.113
    m_w = 1000.0 * L * b * h
    lp = 9.81 / (2 * math.pi * f_tmd) ** 2
    dt = 5e-4  # communication step; the FMU splits it into SPH steps <= its dt, so this bounds the SPH step too
    # (1 ms violates the limit 0.1 h / u_max near resonance: splashes reach ~2 m/s at the walls)
    print(f"{'beta':>6} {'X full':>11} {'eta full':>11} {'X small':>11} {'eta small':>11} {'small/full':>10} {'wall':>6}")
    for beta in a.betas:
        f = beta * f_tmd
        res = []
        t0 = time.time()
        for small in (False, True):
            s = FMU2Slave(guid=md.guid, unzipDirectory=unz, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="tmd")
            s.instantiate()
            s.setReal([vr[k] for k in ("L", "b", "h", "Cl")], [L, b, h, a.cl])
            s.setString([vr["screens"], vr["preset"]], ["0.25,0.5,0.75", a.preset])
            s.setupExperiment(startTime=0.0)
            s.enterInitializationMode()
            s.exitInitializationMode()
            pend = structure.Pendulum(1251.0 - m_w, lp, zeta, small_angle=small, base=excitation.SineBase(a.x0, f, 2.0))
            r = master.run(pend, master.FmuTld(s, vr), dt, a.seconds, record_every=20)
            s.terminate()
            s.freeInstance()
            last = max(int(a.seconds * f / 3), 1)
            res.append((amplitude(r["t"], r["X"], 1 / f, last), amplitude(r["t"], r["eta_left"], 1 / f, last)))
        print(f"{beta:6.2f} {res[0][0]:11.4e} {res[0][1]:11.4e} {res[1][0]:11.4e} {res[1][1]:11.4e} {res[1][1] / res[0][1]:10.3f} {time.time() - t0:6.1f}")
    print("(communication step 5e-4 s bounds the SPH step; eta at x = 0.05 L)")


if __name__ == "__main__":
    main()
