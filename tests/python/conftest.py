"""Shared fixtures of the FMU tests: the packaged FMU, unzipped once per session."""

import os
import pathlib
import subprocess
import shutil
import ctypes

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
from fmpy.fmi1 import calloc, free

ROOT = pathlib.Path(__file__).resolve().parents[2]

# Coarse numerics: these tests check the FMI behaviour, not the physics.
COARSE = {"dp": 0.014, "dt": 1.0e-3}


@pytest.fixture(scope="session")
def fmu_path():
    path = os.environ.get("TLD_FMU")
    if path:
        return path
    subprocess.run(["cargo", "run", "--release", "-q", "-p", "tld-fmu", "--bin", "tld-fmu-package", "--", "target/fmu"], cwd=ROOT, check=True)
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


# The FMU calls the variadic logger as logger(env, name, status, category, "%s", text). On
# x86-64 a variadic call reaches a fixed six-argument callee unchanged, so this logger sees the
# format and the text separately (and checks that user text never is the format). FMPy's own
# logger proxy is not used: it keeps one global Python logger for all instances.
_LOGGER6 = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p)


class Log:
    """Collects the log messages of one instance: (status, category, text)."""

    def __init__(self):
        self.messages = []
        self.formats = set()
        self._fn = _LOGGER6(self._log)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = ctypes.cast(self._fn, fmi2CallbackLoggerTYPE)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)

    def _log(self, env, name, status, category, fmt, text):
        self.formats.add(fmt)
        self.messages.append((status, category.decode(), text.decode()))

    def text(self):
        return "\n".join(m for _, _, m in self.messages)


@pytest.fixture
def make_slave(md, unzipdir):
    """Factory: an instantiated FMU2Slave (with a log collector), freed at the end of the test."""
    made = []

    def make(name="tld", guid=None, logging_on=False):
        log = Log()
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
