"""A seeded random sequence of FMI 2.0 calls on one instance of the FMU, in any order and with
edge-case arguments (NaN, infinities, zero and negative steps, unknown value references,
corrupted serialized states, scenes that are not scenes), run as a child process by
test_fuzz.py so that a signal or an abort shows as the child's exit status.

Usage: python fmi_fuzz.py UNZIPDIR SEED CALLS

Prints one JSON line: the count of each returned status per call, the calls that returned
fmi2Error without logging an error line, the OK steps whose outputs were not finite, and
whether a fresh instance created afterwards in the same process still initialises and steps.
"""

import json
import math
import random
import sys

from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from tld_studies.fmu import LogCollector

OK, ERROR, FATAL = 0, 3, 4

# relative frequency of each call: mostly stepping and I/O, now and then the life cycle
WEIGHTS = {
    "step": 30, "set_inputs": 12, "set_reals": 4, "get_reals": 10, "get_state": 5,
    "set_state": 5, "serialize": 4, "deserialize_noise": 2, "free_state": 3, "reset": 1,
    "terminate": 1, "initialise": 3, "setup": 1, "enter": 1, "exit": 1, "set_scene": 1,
    "set_booleans": 1, "get_booleans": 2, "get_integers": 1, "cancel": 1, "status": 2,
}
REALS = [0.0, -1.0, 1e-300, 1e300, math.nan, math.inf, -math.inf, 5e-4, 7e-3, 1e-3, 0.5, 2.0]
STEPS = [0.0, -1e-3, 1e-300, 1e-12, 3e-5, 2.5e-4, 5e-4, 7.3e-4, 1e-3, 0.01, 0.05, math.nan, math.inf]
SCENES = ["", "0.4,0.6", "0.5", "x", "1.5", "0.1,0.1", "[tank]\nlength = 1", "nan", "0.3,0.5,0.7"]


def fresh_instance_steps(md, unzipdir):
    """A new instance in this process initialises and steps 0.05 s with finite outputs."""
    log = LogCollector()
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="after")
    s.instantiate(callbacks=log.callbacks)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([vr["dp"], vr["dt"]], [0.02, 1e-3])
    s.exitInitializationMode()
    s.setReal([vr["ax"]], [1.0])
    s.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.05)
    out = s.getReal([vr[n] for n in ("Fx", "Fz", "eta_left", "fluid_inside")])
    s.terminate()
    s.freeInstance()
    return all(math.isfinite(v) for v in out) and out[3] == 1.0


def main(unzipdir, seed, calls):
    rng = random.Random(seed)
    md = read_model_description(unzipdir)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    by_type = {t: [v.valueReference for v in md.modelVariables if v.type == t] for t in ("Real", "Boolean", "Integer", "String")}
    outputs = [vr[n] for n in ("Fx", "Fz", "eta_left", "eta_center", "eta_right", "fluid_inside")]
    log = LogCollector()
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="fuzz")
    fmu.instantiate(callbacks=log.callbacks)
    t = 0.0
    states = []

    def initialise():
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal([vr["dp"], vr["dt"]], [0.02, rng.choice([5e-4, 1e-3, 2e-3])])
        fmu.setBoolean([vr["ceiling"]], [rng.random() < 0.3])
        fmu.exitInitializationMode()

    def step():
        nonlocal t
        h = rng.choice(STEPS)
        start = t if rng.random() < 0.9 else rng.choice([0.0, t + 1.0, -1.0])
        fmu.doStep(currentCommunicationPoint=start, communicationStepSize=h)
        t = start + h
        values = fmu.getReal(outputs)
        if not all(math.isfinite(v) for v in values):
            report["non_finite_after_ok_step"].append([start, h, values])

    def set_reals():
        refs = rng.sample(by_type["Real"], rng.randint(0, 4))
        if rng.random() < 0.2:
            refs.append(rng.choice([9999, 2**31 - 1]))
        fmu.setReal(refs, [rng.choice(REALS) for _ in refs])

    def serialize():
        blob = bytearray(fmu.serializeFMUstate(rng.choice(states)))
        for _ in range(rng.choice([0, 0, 1, 3])):
            if blob:
                blob[rng.randrange(len(blob))] ^= 1 << rng.randrange(8)
        if blob and rng.random() < 0.1:
            del blob[rng.randrange(len(blob)):]
        states.append(fmu.deSerializeFMUstate(bytes(blob)))

    def reset():
        nonlocal t
        fmu.reset()
        t = 0.0

    calls_by_name = {
        "step": step,
        "set_inputs": lambda: fmu.setReal([vr["ax"], vr["az"]], [rng.uniform(-3, 3) if rng.random() < 0.95 else rng.choice(REALS) for _ in range(2)]),
        "set_reals": set_reals,
        "get_reals": lambda: fmu.getReal(rng.sample(by_type["Real"], rng.randint(0, len(by_type["Real"])))),
        "get_state": lambda: states.append(fmu.getFMUstate()),
        "set_state": lambda: states and fmu.setFMUstate(rng.choice(states)),
        "serialize": lambda: states and serialize(),
        "deserialize_noise": lambda: states.append(fmu.deSerializeFMUstate(bytes(rng.randrange(256) for _ in range(rng.randint(0, 64))))),
        "free_state": lambda: states and fmu.freeFMUstate(states.pop(rng.randrange(len(states)))),
        "reset": reset,
        "terminate": fmu.terminate,
        "initialise": initialise,
        "setup": lambda: fmu.setupExperiment(startTime=rng.choice([0.0, t, -1.0])),
        "enter": fmu.enterInitializationMode,
        "exit": fmu.exitInitializationMode,
        "set_scene": lambda: fmu.setString([vr["screens"]], [rng.choice(SCENES)]),
        "set_booleans": lambda: fmu.setBoolean(by_type["Boolean"], [rng.random() < 0.5 for _ in by_type["Boolean"]]),
        "get_booleans": lambda: fmu.getBoolean(by_type["Boolean"]),
        "get_integers": lambda: fmu.getInteger(by_type["Integer"]),
        "cancel": lambda: fmu.fmi2CancelStep(fmu.component),
        "status": lambda: fmu.getBooleanStatus(rng.randint(0, 3)),
    }
    report = {"statuses": {}, "error_without_log": [], "non_finite_after_ok_step": [], "fatal": []}
    names, weights = list(WEIGHTS), list(WEIGHTS.values())
    initialise()
    for k in range(calls):
        name = rng.choices(names, weights)[0]
        logged = sum(1 for m in log.messages if m[0] >= ERROR)
        try:
            calls_by_name[name]()
            status = OK
        except FMICallException as e:
            status = e.status
        counts = report["statuses"].setdefault(name, {})
        counts[str(status)] = counts.get(str(status), 0) + 1
        if status == FATAL:
            report["fatal"].append([k, name])
        if status == ERROR and sum(1 for m in log.messages if m[0] >= ERROR) == logged:
            report["error_without_log"].append([k, name])
    for s in states:
        try:
            fmu.freeFMUstate(s)
        except FMICallException:
            pass
    fmu.freeInstance()
    report["fresh_instance_steps"] = fresh_instance_steps(md, unzipdir)
    print(json.dumps(report))


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))
