"""Rust vs Python master parity (issue 5: same numbers for the same inputs to ~1e-9 relative).

Run: python -m pytest cosim/python (needs numpy, cargo).
"""

import io
import pathlib
import subprocess
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).parent))
import tld_cosim_master as m  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]


def rust_case(case):
    out = subprocess.run(["cargo", "run", "--release", "-q", "-p", "tld-cosim", "--example", "parity", "--", case],
                         cwd=ROOT, check=True, capture_output=True, text=True).stdout
    return np.genfromtxt(io.StringIO(out), delimiter=",", names=True)


def close(a, b, rtol=1e-9):
    scale = max(np.max(np.abs(b)), 1e-300)
    err = np.max(np.abs(a - b)) / scale
    assert err < rtol, err


def test_splitmix64():
    assert m.SplitMix64(0).next_u64() == 0xE220A8397B1DCDAF


def test_sdof_parity():
    r = rust_case("sdof")
    noise = m.BandLimitedNoise(0.2, 1.2, 165.0, 512.0, 50.0, 11)
    p = m.run(m.Sdof(4480.0, 31.0, 55100.0, force=noise), m.RigidTld(111.0), 0.005, 60.0, record_every=10)
    close(p["t"], r["t_s"])
    close(p["exc"], r["F_ext_N"])
    close(p["X"], r["X_m"])
    close(p["ax"], r["ax_ms2"])
    close(p["Fx"], r["Fx_N"])


def test_pendulum_parity():
    r = rust_case("pendulum")
    lp = 9.81 / (2.0 * np.pi * 0.55) ** 2
    pend = m.Pendulum(1140.0, lp, 0.003, base=m.SineBase(0.005, 0.56, 2.0))
    p = m.run(pend, m.RigidTld(111.0), 0.002, 60.0, record_every=10)
    close(p["q"], r["q_m_or_rad"])
    close(p["ax"], r["ax_ms2"])
    close(p["az"], r["az_ms2"])
    close(p["Fz"], r["Fz_N"])
