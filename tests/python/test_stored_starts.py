"""The stored equilibrium starts in the FMU's resources/start/ (docs/fmu.md#stored-starts): the
default scene at every preset starts from its stored settled liquid, with the bits of the
settling run; a damaged file is a warning, and the scene then settles as without it. The start
cache (TLD_START_CACHE, docs/fmu.md#the-start-cache) does the same for any scene an instance
settled."""

import math
import pathlib
import shutil

import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave

from tld_studies.fmu import LogCollector

OUTPUTS = ["Fx", "Fz", "eta_left", "eta_center", "eta_right"]
FROM_FILE = "equilibrium start from the stored start"
SETTLES = "no stored start of this scene"


def copy_of(unzipdir, tmp_path, name, starts=True):
    """A copy of the unzipped FMU (its own path: the library is loaded afresh, with an empty
    cache of settled starts), without resources/start/ unless `starts`."""
    d = tmp_path / name
    shutil.copytree(unzipdir, d)
    if not starts:
        shutil.rmtree(d / "resources" / "start")
    return d


def run(d, md, vr, preset, steps=40, h=2.5e-3, reals=None):
    """Initialise the default scene at `preset` (with the Real parameters `reals`) from the
    unzipped FMU `d` and sway it; the outputs after every step and the log."""
    log = LogCollector()
    s = FMU2Slave(guid=md.guid, unzipDirectory=str(d), modelIdentifier=md.coSimulation.modelIdentifier, instanceName="starts")
    s.instantiate(callbacks=log.callbacks, loggingOn=True)
    try:
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.setString([vr["preset"]], [preset])
        if reals:
            s.setReal([vr[k] for k in reals], list(reals.values()))
        s.exitInitializationMode()
        rec = []
        for k in range(steps):
            s.setReal([vr["ax"]], [0.5 * math.sin(2 * math.pi * 0.8 * k * h)])
            s.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            rec.append(s.getReal([vr[n] for n in OUTPUTS]))
        s.terminate()
    finally:
        s.freeInstance()
    return np.array(rec), log


def test_the_package_stores_the_start_of_every_preset(unzipdir):
    names = sorted(p.name for p in (pathlib.Path(unzipdir) / "resources" / "start").iterdir())
    # the empty preset and `standard` are the same liquid: draft, standard, fine, accurate
    assert len(names) == 4, names
    assert all(n.endswith(".start") and len(n) == 16 + len(".start") for n in names), names


@pytest.mark.parametrize("preset", ["", "standard", "draft", "fine", "accurate"])
def test_each_preset_starts_from_its_stored_start(unzipdir, md, vr, tmp_path, preset):
    out, log = run(copy_of(unzipdir, tmp_path, "with"), md, vr, preset, steps=2)
    assert FROM_FILE in log.text(), log.text()
    assert not log.errors(), log.errors()
    assert np.isfinite(out).all()


@pytest.mark.parametrize("preset", ["", "draft"])
def test_a_stored_start_gives_the_bits_of_the_settling_run(unzipdir, md, vr, tmp_path, preset):
    stored, log_a = run(copy_of(unzipdir, tmp_path, "with"), md, vr, preset)
    settled, log_b = run(copy_of(unzipdir, tmp_path, "without", starts=False), md, vr, preset)
    assert FROM_FILE in log_a.text() and SETTLES in log_b.text()
    assert np.array_equal(stored, settled), np.abs(stored - settled).max(axis=0)


def test_a_damaged_stored_start_is_a_warning_and_the_scene_settles(unzipdir, md, vr, tmp_path):
    intact, _ = run(copy_of(unzipdir, tmp_path, "intact"), md, vr, "draft")
    d = copy_of(unzipdir, tmp_path, "damaged")
    for f in (d / "resources" / "start").iterdir():
        b = bytearray(f.read_bytes())
        b[len(b) // 2] ^= 0x01
        f.write_bytes(bytes(b))
    damaged, log = run(d, md, vr, "draft")
    warnings = log.errors()
    assert "checksum mismatch" in warnings and "the equilibrium start settles the scene" in warnings, warnings
    assert np.array_equal(damaged, intact)


def test_the_start_cache_keeps_a_settled_start_for_the_next_process(unzipdir, md, vr, tmp_path, monkeypatch):
    """A scene the package does not store settles once: the instance keeps its settled liquid in
    the start cache, and an instance of a freshly loaded library starts from it with the same
    bits; a damaged cache file is a warning, the scene settles and the file is written again."""
    cache = tmp_path / "cache"
    monkeypatch.setenv("TLD_START_CACHE", str(cache))
    shallower = {"h": 0.1}
    first, log = run(copy_of(unzipdir, tmp_path, "first"), md, vr, "draft", reals=shallower)
    text = log.text()
    assert "no stored start of this scene in the resources or the start cache" in text, text
    assert "kept the settled start in the start cache" in text, text
    files = list(cache.iterdir())
    assert len(files) == 1 and files[0].suffix == ".start", files
    second, log = run(copy_of(unzipdir, tmp_path, "second"), md, vr, "draft", reals=shallower)
    assert "equilibrium start from the start cache" in log.text(), log.text()
    assert "kept the settled start" not in log.text()
    assert np.array_equal(first, second)
    b = bytearray(files[0].read_bytes())
    b[len(b) // 3] ^= 0x04
    files[0].write_bytes(bytes(b))
    third, log = run(copy_of(unzipdir, tmp_path, "third"), md, vr, "draft", reals=shallower)
    assert "checksum mismatch" in log.errors(), log.errors()
    assert "kept the settled start in the start cache" in log.text(), log.text()
    assert np.array_equal(first, third)
    assert files[0].read_bytes() != bytes(b), "the damaged file is written again"
