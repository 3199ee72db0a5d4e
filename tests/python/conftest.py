"""Shared fixtures of the FMU tests: the packaged FMU, unzipped once per pytest run."""

import os
import pathlib
import subprocess
import shutil

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from tld_studies.fmu import LogCollector

ROOT = pathlib.Path(__file__).resolve().parents[2]

# Coarse numerics: these tests check the FMI behaviour, not the physics.
COARSE = {"dp": 0.014, "dt": 1.0e-3}


@pytest.fixture(scope="session")
def fmu_path():
    path = os.environ.get("TLD_FMU")
    if path:
        return path
    subprocess.run(["cargo", "run", "--release", "-q", "-p", "tld-package", "--", "target/fmu"], cwd=ROOT, check=True)
    return str(ROOT / "target" / "fmu" / "TunedLiquidDamper.fmu")


@pytest.fixture(scope="session")
def md(fmu_path):
    return read_model_description(fmu_path)


@pytest.fixture(scope="session")
def unzipdir(fmu_path, tmp_path_factory):
    d = extract(fmu_path, unzipdir=str(tmp_path_factory.mktemp("fmu")))
    yield d
    shutil.rmtree(d, ignore_errors=True)


@pytest.fixture(scope="session")
def vr(md):
    return {v.name: v.valueReference for v in md.modelVariables}


@pytest.fixture
def make_slave(md, unzipdir):
    """Factory: an instantiated FMU2Slave (with a log collector), freed at the end of the test."""
    made = []

    def make(name="tld", guid=None, logging_on=False):
        log = LogCollector()
        s = FMU2Slave(guid=guid or md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        s.log = log
        made.append(s)
        s.instantiate(callbacks=log.callbacks, loggingOn=logging_on)
        return s

    yield make
    for s in made:
        try:
            if s.component is not None:
                s.fmi2FreeInstance(s.component)
        except Exception:
            pass
