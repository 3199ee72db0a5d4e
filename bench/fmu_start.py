"""Wall time of an FMU instance's start (fmi2Instantiate to fmi2ExitInitializationMode) for the
default scene at every preset, from the stored start in resources/start/ and by the settling run
(a copy of the FMU without resources/start/); each run in a fresh copy, so that no settled start
is cached in the process.

    .venv/bin/python bench/fmu_start.py target/fmu/TunedLiquidDamper.fmu [ROUNDS]
"""

import shutil
import sys
import tempfile
import time
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

PRESETS = ["", "draft", "standard", "fine", "accurate"]


def start_time(d, md, preset):
    s = FMU2Slave(guid=md.guid, unzipDirectory=str(d), modelIdentifier=md.coSimulation.modelIdentifier, instanceName="start")
    t = time.perf_counter()
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setString([md_vr(md, "preset")], [preset])
    s.exitInitializationMode()
    wall = time.perf_counter() - t
    s.terminate()
    s.freeInstance()
    return wall


def md_vr(md, name):
    return next(v.valueReference for v in md.modelVariables if v.name == name)


def main():
    fmu = sys.argv[1]
    rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 1
    md = read_model_description(fmu)
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(extract(fmu, unzipdir=str(Path(tmp) / "fmu")))
        print("preset      round  stored start [s]  settling run [s]  ratio")
        n = 0
        for r in range(rounds):
            for preset in PRESETS:
                walls = []
                for stored in (True, False):
                    n += 1
                    d = Path(tmp) / f"copy{n}"
                    shutil.copytree(base, d)
                    if not stored:
                        shutil.rmtree(d / "resources" / "start")
                    walls.append(start_time(d, md, preset))
                    shutil.rmtree(d, ignore_errors=True)
                print(f"{preset or '(empty)':10s}  {r + 1:5d}  {walls[0]:16.3f}  {walls[1]:16.3f}  {walls[1] / walls[0]:6.0f}", flush=True)


if __name__ == "__main__":
    main()
