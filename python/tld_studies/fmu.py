"""TunedLiquidDamper.fmu through FMPy: the file (model description, GUID, content hash), one
extraction per process, and instances with their parameters set by name and a per-instance log.
"""

import atexit
import ctypes
import hashlib
import os
import shutil
import tempfile

from fmpy import extract, read_model_description
from fmpy.fmi1 import calloc, free
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

# The FMU calls the variadic logger as logger(env, name, status, category, "%s", text). On
# x86-64 a variadic call reaches a fixed six-argument callee unchanged, so this logger sees the
# format and the text separately. FMPy's own logger proxy is not used: it keeps one global Python
# logger for all instances.
_LOGGER6 = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                            ctypes.c_char_p, ctypes.c_char_p)


class LogCollector:
    """FMI callbacks that collect the log messages of one instance as ``(status, category, text)``
    (and the format strings the FMU passed, in ``formats``)."""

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
        self.messages.append((status, (category or b"").decode(errors="replace"), (text or b"").decode(errors="replace")))

    def text(self):
        """All messages, one a line."""
        return "\n".join(m for _, _, m in self.messages)

    def errors(self):
        """Messages of status warning or worse (fmi2Warning = 1 …), one a line."""
        return "\n".join(m for s, _, m in self.messages if s >= 1)


def sha256_of(path):
    """Hex SHA-256 of a file's content."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


_EXTRACTED = {}


def _cleanup():
    for d in _EXTRACTED.values():
        shutil.rmtree(d, ignore_errors=True)


atexit.register(_cleanup)


class FmuFile:
    """An FMU file: its model description, GUID and SHA-256; unzipped once per process
    (``unzipdir``). ``expected_guid`` / ``expected_sha256``: refuse a different FMU with a clear
    error (a worker given a stale or foreign file)."""

    def __init__(self, path, expected_guid=None, expected_sha256=None):
        self.path = os.fspath(path)
        if not os.path.isfile(self.path):
            raise FileNotFoundError(f"FMU not found: {self.path}")
        self.md = read_model_description(self.path)
        self.guid = self.md.guid
        if expected_guid is not None and self.guid != expected_guid:
            raise ValueError(f"FMU GUID mismatch: {self.path} has {self.guid}, the study expects {expected_guid}")
        self.sha256 = sha256_of(self.path)
        if expected_sha256 is not None and self.sha256 != expected_sha256:
            raise ValueError(f"FMU content mismatch: {self.path} has SHA-256 {self.sha256[:16]}…, "
                             f"the study expects {expected_sha256[:16]}… (same GUID, another build)")
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.vr = {n: v.valueReference for n, v in self.variables.items()}

    @property
    def unzipdir(self):
        """The extracted FMU (one extraction per process and content)."""
        d = _EXTRACTED.get(self.sha256)
        if d is None:
            d = extract(self.path, unzipdir=tempfile.mkdtemp(prefix="tld-fmu-"))
            _EXTRACTED[self.sha256] = d
        return d

    def check_parameters(self, params):
        """Every problem with a dict of parameter values by name, as one list of strings."""
        problems = []
        for name, value in params.items():
            v = self.variables.get(name)
            if v is None:
                problems.append(f"tld.{name}: the FMU has no such variable (parameters: "
                                f"{', '.join(n for n, x in self.variables.items() if x.causality == 'parameter')})")
            elif v.causality != "parameter":
                problems.append(f"tld.{name}: is an {v.causality}, not a parameter")
            elif v.type == "Boolean" and not isinstance(value, bool):
                problems.append(f"tld.{name}: must be true or false (got {value!r})")
            elif v.type == "String" and not isinstance(value, str):
                problems.append(f"tld.{name}: must be a string (got {value!r})")
            elif v.type == "Real" and (isinstance(value, bool) or not isinstance(value, (int, float))):
                problems.append(f"tld.{name}: must be a number (got {value!r})")
        return problems

    def instantiate(self, params, name="tld"):
        """An initialised :class:`Instance` with ``params`` (dict by variable name) set."""
        return Instance(self, params, name)


class FmuError(RuntimeError):
    """An FMI call failed; the message carries the FMU's log lines."""


class Instance:
    """One FMU2Slave of an :class:`FmuFile`: parameters set, initialisation done (or
    :class:`FmuError` with the FMU's log). ``value(name)`` reads any Real/Boolean/String variable
    (after initialisation the parameters report their effective values, preset applied)."""

    def __init__(self, fmu, params, name):
        problems = fmu.check_parameters(params)
        if problems:
            raise ValueError("; ".join(problems))
        self.fmu, self.log = fmu, LogCollector()
        md = fmu.md
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=fmu.unzipdir,
                               modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self._freed = False
        try:
            self.slave.instantiate(callbacks=self.log.callbacks, loggingOn=False)
            by_type = {"Real": ([], []), "Boolean": ([], []), "String": ([], [])}
            for k, v in params.items():
                t = fmu.variables[k].type
                if t == "Real":
                    v = float(v)
                by_type[t][0].append(fmu.vr[k])
                by_type[t][1].append(v)
            setters = {"Real": self.slave.setReal, "Boolean": self.slave.setBoolean, "String": self.slave.setString}
            for t, (vrs, vals) in by_type.items():
                if vrs:
                    setters[t](vrs, vals)
            self.slave.setupExperiment(startTime=0.0)
            self.slave.enterInitializationMode()
            self.slave.exitInitializationMode()
        except Exception as e:
            self.close()
            raise FmuError(self.describe(e)) from e

    def describe(self, e):
        """``e`` followed by the FMU's warning and error log lines."""
        log = self.log.errors()
        return f"{e}: {log}" if log else str(e)

    def value(self, name):
        """Current value of a Real, Boolean or String variable."""
        v = self.fmu.variables[name]
        vr = [v.valueReference]
        if v.type == "Real":
            return self.slave.getReal(vr)[0]
        if v.type == "Boolean":
            return bool(self.slave.getBoolean(vr)[0])
        if v.type == "String":
            return self.slave.getString(vr)[0].decode()
        raise TypeError(f"{name}: type {v.type}")

    def close(self):
        """Free the instance (the shared library stays loaded for the next instance)."""
        if not self._freed and getattr(self.slave, "component", None) is not None:
            self._freed = True
            self.slave.fmi2FreeInstance(self.slave.component)
