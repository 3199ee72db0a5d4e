"""Random FMI call sequences (fmi_fuzz.py, in a child process) never end the host: no signal,
no fmi2Fatal, every fmi2Error with a log line, finite outputs after every accepted step, and the
library still serves a new instance afterwards."""

import json
import pathlib
import subprocess
import sys

import pytest

CHILD = pathlib.Path(__file__).with_name("fmi_fuzz.py")


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_random_call_sequences_never_end_the_host(unzipdir, seed):
    r = subprocess.run([sys.executable, str(CHILD), unzipdir, str(seed), "600"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, f"exit {r.returncode}\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}"
    report = json.loads(r.stdout.strip().splitlines()[-1])
    assert report["fatal"] == [], report["fatal"]
    assert report["error_without_log"] == [], report["error_without_log"]
    assert report["non_finite_after_ok_step"] == [], report["non_finite_after_ok_step"]
    assert report["fresh_instance_steps"]
    # the sequence exercised the calls it is meant to: accepted steps and refused calls both
    steps = report["statuses"]["step"]
    assert steps.get("0", 0) > 0 and steps.get("3", 0) > 0, steps
