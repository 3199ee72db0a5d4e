"""Parameter studies on Dask (tld_studies): the smoke study on the embedded LocalCluster, resumption,
a killed worker, error rows, bit-equality with a direct run, and an external scheduler + workers.

Every comparison between runs is exact (the same bits), on the columns that are functions of the
case (``tld_studies.deterministic`` drops wall time, worker name, thread count, FMU hash)."""

import math
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

from tld_studies import case_key, deterministic, load, run_case, run_study
from tld_studies.fmu import FmuFile, sha256_of
from tld_studies.store import read_csv

ROOT = pathlib.Path(__file__).resolve().parents[2]
SMOKE = ROOT / "examples" / "studies" / "smoke.toml"


def cli(*args, timeout=600):
    """``python -m tld_studies ARGS`` (no progress bar, dashboard on a free port)."""
    p = subprocess.run([sys.executable, "-m", "tld_studies", *map(str, args), "--no-progress", "--dashboard", ":0"],
                       capture_output=True, text=True, timeout=timeout)
    assert p.returncode == 0, p.stderr
    return p


def table_of(out):
    return read_csv(pathlib.Path(out) / "results.csv")


def same_bits(a, b):
    """Two study tables hold the same cases with the same values, bit for bit."""
    a = deterministic(a).sort_values("key").reset_index(drop=True)
    b = deterministic(b).sort_values("key").reset_index(drop=True)
    pd.testing.assert_frame_equal(a, b, check_exact=True)


@pytest.fixture(scope="module")
def smoke(fmu_path, tmp_path_factory):
    """One uninterrupted run of the smoke study on the embedded cluster: (out, stderr)."""
    out = tmp_path_factory.mktemp("smoke") / "out"
    p = cli("run", SMOKE, "--out", out, "--fmu", fmu_path)
    return out, p.stderr


def test_smoke_study_gives_4_rows_and_a_rerun_skips_all_4(smoke, fmu_path):
    out, log = smoke
    assert "4 cases, 0 finished, 4 to run" in log
    assert "embedded LocalCluster: 2 workers" in log
    t = table_of(out)
    assert len(t) == 4 and t["key"].is_unique
    assert (t["status"] == "ok").all(), t["error"].tolist()
    assert sorted(os.listdir(out / "cases")) == sorted(f"{k}.csv" for k in t["key"])
    # Physics of the rows: the lid case has G/h = 0.5, the open tank none; the liquid stays in; a
    # TLD-equipped structure under the same force moves less than the bare one (analytic RMS).
    assert sorted(t["G_over_h"].tolist()) == [0.5, 0.5, math.inf, math.inf]
    assert (t["fluid_inside"] == 1.0).all()
    assert (t["rms_X"] < t["rms_X_bare"]).all()
    assert (t["zeta_eff"] > t["zeta_s"]).all()
    assert (out / "zeta_eff_vs_Lambda.svg").is_file()
    # The lid changes the liquid at rest: that scene settled and its settled liquid is in the
    # study's start cache (the open tank's is the package's stored start of the default scene).
    assert f"TLD_START_CACHE={out / 'starts'}" in log
    assert len(list((out / "starts").glob("*.start"))) == 1, list((out / "starts").iterdir())

    t0 = time.monotonic()
    again = cli("run", SMOKE, "--out", out, "--fmu", fmu_path)
    assert "4 cases, 4 finished, 0 to run" in again.stderr
    assert "LocalCluster" not in again.stderr  # nothing to run: no cluster started
    assert time.monotonic() - t0 < 30
    same_bits(table_of(out), t)


def test_a_case_equals_a_direct_single_process_run_to_the_bit(smoke, fmu_path):
    out, _ = smoke
    study = load(SMOKE)
    f = FmuFile(fmu_path)
    ref = {"path": f.path, "name": os.path.basename(f.path), "guid": f.guid, "sha256": f.sha256, "uploaded": False}
    case = study.cases[3]  # the lid at G/h = 0.5 under the larger force
    row, hist = run_case(case, ref, keep_history=True)
    assert row["status"] == "ok", row["error"]
    study_row = table_of(out).set_index("key").loc[case_key(case, f.guid)]
    results = [k for k, v in row.items() if isinstance(v, float) and k not in ("wall_s", "sim_per_wall")]
    assert len(results) > 20
    for k in results:
        a, b = row[k], study_row[k]
        assert a == b or (math.isnan(a) and math.isnan(b)), (k, a, b)
    assert row["rms_X"] == math.sqrt(sum(x * x for x in hist["X"][40:]) / len(hist["X"][40:]))


def wait_for_rows(out, n, proc, timeout=300):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        d = out / "cases"
        if d.is_dir() and len([f for f in os.listdir(d) if f.endswith(".csv")]) >= n:
            return
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.2)
    raise TimeoutError(f"fewer than {n} rows after {timeout} s")


def start_study(out, fmu_path):
    return subprocess.Popen([sys.executable, "-m", "tld_studies", "run", str(SMOKE), "--out", str(out), "--fmu", fmu_path,
                             "--no-progress", "--dashboard", ":0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)


def test_a_killed_worker_is_retried_and_every_case_runs_once_with_the_same_numbers(smoke, fmu_path, tmp_path):
    out = tmp_path / "out"
    p = start_study(out, fmu_path)
    try:
        wait_for_rows(out, 1, p)
        # The worker that finished the first case is running another one now (3 left, 2 workers).
        first = read_csv(next((out / "cases").glob("*.csv")))
        pid = int(first["worker"][0].rsplit(":", 1)[1])
        os.kill(pid, signal.SIGKILL)
        _, err = p.communicate(timeout=600)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
    assert p.returncode == 0, err
    t = table_of(out)
    assert len(t) == 4 and (t["status"] == "ok").all(), t["error"].tolist()
    assert not os.path.exists(f"/proc/{pid}")
    again = cli("run", SMOKE, "--out", out, "--fmu", fmu_path)
    assert "4 finished, 0 to run" in again.stderr
    same_bits(table_of(out), table_of(smoke[0]))


def test_a_killed_study_resumes_where_it_stopped(smoke, fmu_path, tmp_path):
    out = tmp_path / "out"
    p = start_study(out, fmu_path)
    try:
        wait_for_rows(out, 1, p)
    finally:
        os.killpg(p.pid, signal.SIGKILL)  # the client, its cluster and its workers
        p.communicate()
    before = {f.stem for f in (out / "cases").glob("*.csv")}
    assert 1 <= len(before) < 4
    again = cli("run", SMOKE, "--out", out, "--fmu", fmu_path, "--history")
    assert f"4 cases, {len(before)} finished, {4 - len(before)} to run" in again.stderr
    t = table_of(out)
    assert len(t) == 4 and t["key"].is_unique
    same_bits(t, table_of(smoke[0]))
    # The cases run again wrote their time histories: 10 s at 0.05 s, and the row's RMS is theirs.
    for _, row in t[~t["key"].isin(before)].iterrows():
        h = read_csv(out / "histories" / f"{row['key']}.csv.gz")
        assert len(h) == 201 and h["t"].iloc[-1] == 10.0
        x = h["X"].to_numpy()[40:]
        assert row["rms_X"] == math.sqrt(sum(v * v for v in x) / len(x))


ERRORS = """
name = "errors"
[base]
duration = 1.0
[base.structure]
kind = "sdof"
ms = 4480.0
cs = 31.0
ks = 55100.0
[base.excitation]
kind = "noise"
sigma = 52.4
[base.tld]
preset = "draft"
[[cases]]
tld = { h = -0.05 }                     # impossible depth: the FMU refuses it
[[cases]]
tld = { depth = 0.1 }                   # no such FMU parameter
[[cases]]
structure = { ms = 0.1, ks = 1.23 }     # liquid 1000 times heavier than the structure: the explicit coupling blows up
"""


def test_impossible_parameters_and_a_blow_up_are_error_rows(fmu_path, tmp_path):
    study = tmp_path / "errors.toml"
    study.write_text(ERRORS)
    t = run_study(load(study), tmp_path / "out", fmu=fmu_path, workers=1, threads=1, progress=False,
                  dashboard_address=":0", quiet=True)
    assert len(t) == 3
    assert (t["status"] == "error").all()
    msg = t["error"].tolist()
    assert "fmi2ExitInitializationMode" in msg[0] and "h (tank.depth): must be a finite number > 0" in msg[0], msg[0]
    assert "tld.depth: the FMU has no such variable" in msg[1], msg[1]
    assert "TLD step failed at t = " in msg[2] and "time-step limit violated" in msg[2], msg[2]
    # Error rows are finished cases: a re-run skips them, --retry-errors runs them again.
    again = run_study(load(study), tmp_path / "out", fmu=fmu_path, workers=1, threads=1, progress=False,
                      dashboard_address=":0", quiet=True, retry_errors=True)
    assert again["error"].tolist() == msg


def test_a_worker_refuses_an_fmu_with_another_guid(fmu_path):
    with pytest.raises(ValueError, match="FMU GUID mismatch"):
        FmuFile(fmu_path, expected_guid="{00000000-0000-0000-0000-000000000000}")
    with pytest.raises(ValueError, match="FMU content mismatch"):
        FmuFile(fmu_path, expected_sha256="0" * 64)
    assert FmuFile(fmu_path).sha256 == sha256_of(fmu_path)


def test_the_same_study_on_a_separate_scheduler_and_workers_gives_the_same_table(smoke, fmu_path, tmp_path):
    dask = shutil.which("dask", path=os.path.dirname(sys.executable)) or "dask"
    sched_file = tmp_path / "scheduler.json"
    env = {**os.environ, "RAYON_NUM_THREADS": "1"}
    scheduler = subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                  "--scheduler-file", str(sched_file)], cwd=tmp_path, env=env,
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers = None
    try:
        for _ in range(300):
            if sched_file.is_file() and sched_file.stat().st_size > 0:
                break
            time.sleep(0.1)
        import json
        address = json.loads(sched_file.read_text())["address"]
        (tmp_path / "w").mkdir()
        workers = subprocess.Popen([dask, "worker", address, "--nworkers", "2", "--nthreads", "1", "--no-dashboard",
                                    "--local-directory", str(tmp_path / "w")], cwd=tmp_path / "w", env=env,
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        p = cli("run", SMOKE, "--out", tmp_path / "out", "--fmu", fmu_path, "--scheduler", address)
        assert f"{address}: " in p.stderr and "RAYON_NUM_THREADS=1" in p.stderr
    finally:
        for proc in (workers, scheduler):
            if proc is not None:
                proc.terminate()
                try:
                    proc.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    proc.kill()
    same_bits(table_of(tmp_path / "out"), table_of(smoke[0]))


def test_an_open_tank_has_no_freeboard_ratio():
    from tld_studies.case import summarise

    t = [0.05 * k for k in range(40)]
    rec = {"t": t, "X": [0.0] * 40, "ax": [0.0] * 40,
           "eta_left": [0.01] * 40, "eta_center": [0.0] * 40, "eta_right": [-0.02] * 40}
    closed = summarise(rec, None, 0.0, None, 0.04, 1.0)
    assert closed["max_eta_over_G"] == pytest.approx(0.5)
    assert math.isnan(summarise(rec, None, 0.0, None, math.inf, 1.0)["max_eta_over_G"])
