"""The Python staggered master (tld_studies) against the Rust one (tld-cosim's `parity` example) on
the same inputs with a rigid liquid: the same numbers to 1e-9 relative (the noise samples differ
at ~1e-16 between numpy's and rustfft's inverse FFTs; everything else is the same arithmetic)."""

import io
import math
import pathlib
import subprocess

import numpy as np

from tld_studies import excitation, master, structure

ROOT = pathlib.Path(__file__).resolve().parents[2]


def rust_case(case):
    out = subprocess.run(["cargo", "run", "--release", "-q", "-p", "tld-cosim", "--example", "parity", "--", case],
                         cwd=ROOT, check=True, capture_output=True, text=True).stdout
    return np.genfromtxt(io.StringIO(out), delimiter=",", names=True)


def close(a, b, rtol=1e-9):
    scale = max(np.max(np.abs(b)), 1e-300)
    err = np.max(np.abs(a - b)) / scale
    assert err < rtol, err


def test_splitmix64_matches_the_reference_output():
    assert excitation.SplitMix64(0).next_u64() == 0xE220A8397B1DCDAF


def test_sdof_under_noise_matches_the_rust_master():
    r = rust_case("sdof")
    noise = excitation.BandLimitedNoise(0.2, 1.2, 165.0, 512.0, 50.0, 11)
    p = master.run(structure.Sdof(4480.0, 31.0, 55100.0, force=noise), master.RigidTld(111.0), 0.005, 60.0,
                   record_every=10)
    close(p["t"], r["t_s"])
    close(p["exc"], r["F_ext_N"])
    close(p["X"], r["X_m"])
    close(p["ax"], r["ax_ms2"])
    close(p["Fx"], r["Fx_N"])


def test_full_pendulum_on_a_sine_base_matches_the_rust_master():
    r = rust_case("pendulum")
    w = 2.0 * math.pi * 0.55
    pend = structure.Pendulum(1140.0, 9.81 / (w * w), 0.003, base=excitation.SineBase(0.005, 0.56, 2.0))
    p = master.run(pend, master.RigidTld(111.0), 0.002, 60.0, record_every=10)
    close(p["q"], r["q_m_or_rad"])
    close(p["ax"], r["ax_ms2"])
    close(p["az"], r["az_ms2"])
    close(p["Fz"], r["Fz_N"])
