#!/usr/bin/env python3
"""Drive the TunedLiquidDamper FMU with a sine base motion in FMPy; plot Fx and the wave heights.

The tank follows X(t) = X0 sin(2 pi f t), so its absolute acceleration (the FMU input) is
ax = -X0 (2 pi f)^2 sin(2 pi f t). Nothing else is coupled (no structure): a shaking-table test.

    bash tests/python/run.sh          # once: creates .venv with FMPy (or: pip install fmpy matplotlib)
    .venv/bin/python examples/fmpy_sine.py --x0 0.005 --frequency 0.55 --duration 10 --preset draft

Writes target/fmpy_sine.csv and, when matplotlib is installed, target/fmpy_sine.png.
"""

import argparse
import pathlib
import subprocess
import sys
import time

import numpy as np
from fmpy import simulate_fmu

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_FMU = ROOT / "target" / "fmu" / "TunedLiquidDamper.fmu"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--fmu", default=str(DEFAULT_FMU), help="path of TunedLiquidDamper.fmu (built if missing)")
    p.add_argument("--x0", type=float, default=0.005, help="base displacement amplitude X0 (m)")
    p.add_argument("--frequency", type=float, default=0.55, help="excitation frequency f (Hz); T3 f1 = 0.546 Hz")
    p.add_argument("--duration", type=float, default=10.0, help="simulated time (s)")
    p.add_argument("--step", type=float, default=0.01, help="communication step (s)")
    p.add_argument("--preset", default="draft", help="FMU preset: draft, standard, fine, or '' for dp/dt")
    p.add_argument("--screens", default="0.4,0.6", help="screen positions as fractions of L ('' = none)")
    p.add_argument("--out", default=str(ROOT / "target" / "fmpy_sine"), help="output path without extension")
    a = p.parse_args()

    fmu = pathlib.Path(a.fmu)
    if not fmu.exists():
        print(f"{fmu} missing: packaging it")
        subprocess.run(["cargo", "run", "--release", "-q", "-p", "tld-package", "--", str(fmu.parent)], cwd=ROOT, check=True)

    w = 2 * np.pi * a.frequency
    t = np.arange(0.0, a.duration + a.step / 2, a.step)
    signal = np.array(
        list(zip(t, -a.x0 * w**2 * np.sin(w * t), np.zeros_like(t))),
        dtype=[("time", np.float64), ("ax", np.float64), ("az", np.float64)],
    )
    start = {"screens": a.screens}
    if a.preset:
        start["preset"] = a.preset
    t0 = time.perf_counter()
    res = simulate_fmu(
        str(fmu),
        stop_time=a.duration,
        output_interval=a.step,
        input=signal,
        start_values=start,
        output=["Fx", "Fz", "eta_left", "eta_center", "eta_right", "fluid_inside"],
    )
    wall = time.perf_counter() - t0
    print(f"simulated {a.duration} s in {wall:.1f} s wall ({wall / a.duration:.2f} wall-s per simulated s)")
    print(f"max |Fx| = {np.abs(res['Fx']).max():.2f} N, max |eta_left| = {np.abs(res['eta_left']).max() * 1000:.1f} mm, "
          f"fluid inside at the end = {res['fluid_inside'][-1]:.4f}")

    out = pathlib.Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    ax_in = np.interp(res["time"], signal["time"], signal["ax"])
    table = np.column_stack([res["time"], ax_in, res["Fx"], res["Fz"], res["eta_left"], res["eta_center"], res["eta_right"], res["fluid_inside"]])
    np.savetxt(out.with_suffix(".csv"), table, delimiter=",", header="time,ax,Fx,Fz,eta_left,eta_center,eta_right,fluid_inside", comments="")
    print(f"wrote {out.with_suffix('.csv')}")

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not installed: no plot (pip install matplotlib)")
        return 0
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
    top.plot(res["time"], res["Fx"], label="Fx (FMU)")
    m_w = 1000 * 0.966 * 0.966 * 0.119
    top.plot(res["time"], -m_w * ax_in, "--", lw=0.8, label="-m_w ax (rigid liquid)")
    top.set_ylabel("Fx (N)")
    top.legend(loc="upper left")
    top.set_title(f"T3 tank, X0 = {a.x0 * 1000:g} mm, f = {a.frequency:g} Hz, screens '{a.screens}', preset '{a.preset}'")
    for name in ["eta_left", "eta_center", "eta_right"]:
        bottom.plot(res["time"], res[name] * 1000, label=name)
    bottom.set_ylabel("eta (mm)")
    bottom.set_xlabel("time (s)")
    bottom.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(out.with_suffix(".png"), dpi=120)
    print(f"wrote {out.with_suffix('.png')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
