"""Run a study on Dask: one task per case, each driving one FMU instance.

* **Embedded** (no scheduler address): a ``LocalCluster`` of worker processes, each running one case
  at a time with ``RAYON_NUM_THREADS`` solver threads, workers × threads ≤ cores
  (:func:`default_split`). The FMU is read from its path. The workers share a start cache
  (:func:`start_cache_of`), so each scene settles once for the study and its re-runs.
* **Any Dask cluster** (``scheduler="tcp://HOST:PORT"``): the FMU is sent to every worker with
  ``Client.upload_file`` (also to workers that join later), or read from a path all workers see
  (``upload=False``); each worker checks the file's GUID and SHA-256 against the study's.

Nothing is lost: each case's row is written the moment its task ends; a re-run skips finished
keys; a case whose worker dies is run again by Dask (the scheduler reschedules it; after
``distributed.scheduler.allowed-failures`` deaths it is recorded as an error row), and a case that
fails (bad parameter, FMU error, blow-up) is an error row with its message.
"""

import math
import os
import sys
import time

from . import __version__, plots
from .case import RUN_COLUMNS, run_case
from .fmu import FmuFile
from .progress import Progress
from .store import Store
from .study import case_key, flatten

PROGRESS_TOPIC = "tld-studies-progress"

MEASURED_THREADS_PER_WORKER = 1
"""Solver threads per worker of the embedded cluster: independent cases scale across processes,
one case's step across threads only as far as its fork-joins allow (docs/studies.md, "The
embedded cluster and its split")."""


def default_split(cores=None, workers=None, threads=None):
    """``(workers, threads)`` of the embedded cluster with workers × threads ≤ cores: by default
    :data:`MEASURED_THREADS_PER_WORKER` threads and as many workers as fit."""
    cores = cores or os.cpu_count() or 1
    if workers and threads:
        return workers, threads
    if workers:
        return workers, max(cores // workers, 1)
    threads = threads or min(MEASURED_THREADS_PER_WORKER, cores)
    return max(cores // threads, 1), threads


def worker_info():
    """What a worker runs with (checked before a study starts)."""
    return {"tld_studies": __version__, "RAYON_NUM_THREADS": os.environ.get("RAYON_NUM_THREADS"),
            "cores": os.cpu_count()}


def case_task(case, key, fmu_ref, keep_history):
    """The Dask task of one case: :func:`tld_studies.case.run_case` reporting its simulated time
    as worker events about once a second."""
    from distributed import get_worker

    w = get_worker()
    last = [0.0]

    def progress(t):
        now = time.monotonic()
        if now - last[0] >= 1.0:
            last[0] = now
            w.log_event(PROGRESS_TOPIC, {"key": key, "t": t})

    return run_case(case, fmu_ref, keep_history, progress)


def resolve_fmu(fmu=None, study=None):
    """The FMU path: the argument, else the study's ``fmu``, else ``$TLD_FMU``, else
    ``target/fmu/TunedLiquidDamper.fmu`` under the current directory."""
    path = fmu or (study.fmu if study else None) or os.environ.get("TLD_FMU") or os.path.join("target", "fmu", "TunedLiquidDamper.fmu")
    if not os.path.isfile(path):
        raise FileNotFoundError(f"FMU not found: {path} (give --fmu, set TLD_FMU, or package it: "
                                f"cargo run --release -p tld-package -- target/fmu)")
    return os.path.abspath(path)


def error_row(case, message):
    """The row of a case whose task did not return (e.g. its workers kept dying)."""
    return {"status": "error", "error": message, **flatten(case)}


def study_table(store, keys, study):
    """The study's table: its finished rows in study order, plus ``Lambda`` =
    ``excitation.sigma / sigma_ref`` when the study sets ``sigma_ref``."""
    table = store.table(keys)
    if study.sigma_ref and "excitation.sigma" in table:
        table["Lambda"] = table["excitation.sigma"] / study.sigma_ref
    return table


def _say(msg, quiet):
    if not quiet:
        print(msg, file=sys.stderr, flush=True)


def run_study(study, out, scheduler=None, workers=None, threads=None, fmu=None, upload=None,
              retry_errors=False, history=None, progress=True, retries=2, dashboard_address=":8787",
              quiet=False):
    """Run the pending cases of ``study`` (a :class:`tld_studies.study.Study`) into ``out`` and
    return the study's table (pandas DataFrame, study order).

    ``scheduler``: address of a running Dask scheduler, or ``None`` for the embedded cluster of
    ``workers`` processes × ``threads`` solver threads (:func:`default_split`). ``upload``: send
    the FMU to the workers (default: only for an external scheduler). ``retry_errors``: run error
    rows again. ``history``: write time histories (default: the study's ``history``)."""
    fmu_path = resolve_fmu(fmu, study)
    f = FmuFile(fmu_path)
    store = Store(out)
    keys = [case_key(c, f.guid) for c in study.cases]
    if len(set(keys)) != len(keys):
        dup = len(keys) - len(set(keys))
        raise ValueError(f"{study.name}: {dup} cases are identical to others (same inputs, same key)")
    done = store.finished()
    if retry_errors:
        store.forget_errors([k for k in keys if k in done and done[k].get("status") == "error"])
    other = {r.get("fmu_sha256") for k, r in done.items() if k in keys and isinstance(r.get("fmu_sha256"), str)} - {f.sha256}
    if other:
        _say(f"note: some finished cases were computed with another build of the FMU (same GUID, "
             f"SHA-256 {', '.join(s[:12] for s in other)}); delete their rows in {store.cases_dir} to redo them", quiet)
    pending = [(k, c) for k, c in zip(keys, study.cases) if k not in done]
    keep_history = study.history if history is None else history
    _say(f"{study.name}: {len(keys)} cases, {len(keys) - len(pending)} finished, {len(pending)} to run", quiet)
    t_start = time.monotonic()
    if pending:
        _run_pending(pending, store, f, scheduler, workers, threads, upload, keep_history, progress,
                     retries, dashboard_address, quiet, keys, study)
    table = study_table(store, keys, study)
    path = store.write_table(table)
    written = plots.write_study_plots(table, study, store.out) if len(table) else []
    el = time.monotonic() - t_start
    if pending:
        ran = table[table["key"].isin([k for k, _ in pending])]
        sim = float(ran["sim_s"].fillna(0).sum()) if "sim_s" in ran else 0.0
        _say(f"ran {len(pending)} cases: {sim:.0f} simulated s in {el:.0f} wall s = "
             f"{sim / el if el > 0 else math.nan:.2f} simulated s per wall s", quiet)
    n_err = int((table["status"] == "error").sum()) if len(table) else 0
    _say(f"table: {path} ({len(table)} rows, {n_err} errors)" + "".join(f"\nplot: {p}" for p in written), quiet)
    return table


def start_cache_of(out):
    """The start cache of the embedded cluster's workers (``TLD_START_CACHE``, docs/fmu.md "The
    start cache"): the caller's ``TLD_START_CACHE``, else ``OUT/starts``. Its workers keep the
    settled liquid of every scene that settles there, so other workers and a re-run of the study
    start those scenes from it with the same bits instead of settling them again."""
    return os.environ.get("TLD_START_CACHE") or os.path.join(os.path.abspath(out), "starts")


def _run_pending(pending, store, f, scheduler, workers, threads, upload, keep_history, progress,
                 retries, dashboard_address, quiet, keys, study):
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    start_cache = start_cache_of(store.out)
    if scheduler is None:
        n, t = default_split(workers=workers, threads=threads)
        if n * t > (os.cpu_count() or 1):
            _say(f"warning: {n} workers x {t} threads exceed the {os.cpu_count()} cores", quiet)
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               env={"RAYON_NUM_THREADS": str(t), "TLD_START_CACHE": start_cache},
                               dashboard_address=dashboard_address)
        client = Client(cluster)
        upload = bool(upload)
    else:
        client = Client(scheduler)
        upload = True if upload is None else upload
        client.wait_for_workers(1, timeout=300)
    try:
        try:
            info = client.run(worker_info)
        except ImportError as e:
            raise RuntimeError(f"the workers cannot import tld_studies ({e}): install it in their "
                               f"environment (pip install ./python)") from e
        threads_seen = sorted({str(i["RAYON_NUM_THREADS"]) for i in info.values()})
        unset = sum(1 for i in info.values() if not i["RAYON_NUM_THREADS"])
        if unset:
            _say(f"warning: RAYON_NUM_THREADS is not set on {unset} workers: each runs as many solver "
                 f"threads as its host has cores (set it so that workers x threads <= cores)", quiet)
        versions = sorted({i["tld_studies"] for i in info.values()})
        if versions != [__version__]:
            raise RuntimeError(f"workers run tld_studies {versions}, this client {__version__}")
        _say(f"{'embedded LocalCluster' if cluster else scheduler}: {len(info)} workers, "
             f"RAYON_NUM_THREADS={'/'.join(threads_seen)}"
             + (f", TLD_START_CACHE={start_cache}" if cluster else ""), quiet)
        if client.dashboard_link:
            _say(f"dashboard: {client.dashboard_link}", quiet)
        ref = {"path": f.path, "name": os.path.basename(f.path), "guid": f.guid, "sha256": f.sha256, "uploaded": upload}
        if upload:
            client.upload_file(f.path)
        sim_total = sum(c["duration"] for _, c in pending)
        bar = Progress(len(pending), sim_total, enabled=progress and not quiet)
        client.subscribe_topic(PROGRESS_TOPIC, lambda ev: bar.report(ev[1]["key"], ev[1]["t"]))
        futures = {}
        for k, c in pending:
            fut = client.submit(case_task, c, k, ref, keep_history, key=f"case-{k}", retries=retries, pure=False)
            futures[fut] = (k, c)
        try:
            for fut in as_completed(futures):
                k, c = futures[fut]
                try:
                    row, hist = fut.result()
                except Exception as e:  # the task never returned: e.g. KilledWorker
                    row, hist = error_row(c, f"{type(e).__name__}: {e}"), None
                store.write_case(k, row, hist)
                fut.release()
                bar.finish_case(k, c["duration"], row["status"] == "ok", label=f"case {keys.index(k)} ({k})")
                store.write_table(study_table(store, keys, study))
        finally:
            bar.close()
            client.unsubscribe_topic(PROGRESS_TOPIC)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def deterministic(table):
    """The table without the columns that describe the run (:data:`RUN_COLUMNS`): what must be the
    same bits in every run of the same cases."""
    return table.drop(columns=[c for c in RUN_COLUMNS if c in table.columns])
