"""One case of a study: build the structure and its excitation, instantiate the FMU with the case's
parameters, co-simulate with the staggered master and reduce the record to one row of results.

:func:`run_case` is the whole computation of a case; a Dask task calls it, and so does a direct
single-process run (the same numbers to the bit). A case that fails — bad input, an FMU error, a
blow-up — gives a row with ``status = "error"`` and the message instead of an exception.
"""

import math
import os
import socket
import time

from . import master, post, structure
from .excitation import noise_of
from .fmu import FmuError, FmuFile
from .study import flatten

RUN_COLUMNS = ("wall_s", "sim_per_wall", "worker", "rayon_threads", "fmu_sha256")
"""Columns that describe the run rather than the case (they differ between runs of the same
case); every other column is a function of the case's inputs and the FMU."""

_FMUS = {}


def fmu_for(ref):
    """The :class:`FmuFile` a task is given, opened once per process and checked against the
    study's GUID and SHA-256. ``ref``: ``{"path", "name", "guid", "sha256", "uploaded"}``; an
    uploaded FMU is looked up in the Dask worker's local directory (``Client.upload_file``)."""
    path = ref["path"]
    if ref.get("uploaded"):
        from distributed import get_worker
        path = os.path.join(get_worker().local_directory, ref["name"])
    k = (path, ref["sha256"])
    if k not in _FMUS:
        _FMUS[k] = FmuFile(path, expected_guid=ref["guid"], expected_sha256=ref["sha256"])
    return _FMUS[k]


def _freeboard(h, big_h, ceiling):
    return (big_h - h) if ceiling else math.inf


def summarise(rec, st, fs_skip, sigma_bare, freeboard, fluid_inside):
    """Result columns of a record ``rec`` (:func:`tld_studies.master.run` columns)."""
    t = rec["t"]
    fs = 1.0 / (t[1] - t[0]) if len(t) > 1 else math.nan
    skip = fs_skip
    r = {
        "rms_X": post.rms(rec["X"], fs, skip),
        "peak_X": post.peak(rec["X"], fs, skip),
        "rms_ax": post.rms(rec["ax"], fs, skip),
        "peak_ax": post.peak(rec["ax"], fs, skip),
    }
    for p in ("eta_left", "eta_center", "eta_right"):
        r[f"rms_{p}"] = post.rms(rec[p], fs, skip)
        r[f"peak_{p}"] = post.peak(rec[p], fs, skip)
    max_eta = max(post.peak(rec[p], fs, 0.0) for p in ("eta_left", "eta_center", "eta_right"))
    r["max_eta"] = max_eta
    # An open tank has no freeboard to exceed: the ratio is undefined (an empty cell), not 0.
    r["max_eta_over_G"] = max_eta / freeboard if math.isfinite(freeboard) else math.nan
    r["fluid_inside"] = fluid_inside
    if isinstance(st, structure.Sdof):
        r["zeta_s"] = st.zeta
        r["rms_X_bare"] = sigma_bare
        r["zeta_eff"] = post.effective_damping(st.zeta, sigma_bare, r["rms_X"]) if sigma_bare is not None else math.nan
    return r


def run_case(case, fmu_ref, keep_history=False, progress=None):
    """Run one case; returns ``(row, history)`` — the row a dict of inputs (flattened, e.g.
    ``tld.H``) and results, the history the dict of recorded columns if ``keep_history`` (else
    ``None``). ``progress(t)`` is called now and then with the simulated time."""
    row = {"status": "ok", "error": ""}
    row.update(flatten(case))
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    row["rayon_threads"] = os.environ.get("RAYON_NUM_THREADS", "")
    t0 = time.perf_counter()
    inst = None
    hist = None
    try:
        fmu = fmu_for(fmu_ref)
        row["fmu_sha256"] = fmu.sha256
        exc = case.get("excitation", {"kind": "none"})
        st = structure.build(case.get("structure", {}), exc)
        params = dict(case.get("tld", {}))
        inst = fmu.instantiate(params, name="case")
        h, big_h, ceiling, dt_fmu = inst.value("h"), inst.value("H"), inst.value("ceiling"), inst.value("dt")
        g_free = _freeboard(h, big_h, ceiling)
        row.update({"h": h, "H": big_h, "ceiling": ceiling, "G_over_h": g_free / h})
        dt = case.get("comm_step", dt_fmu)
        duration = case["duration"]
        record_dt = case.get("record_dt", 0.05)
        every = max(int(round(record_dt / dt)), 1)
        skip = case.get("skip", 0.15 * duration)
        row.update({"comm_step_used": dt, "skip_used": skip})
        tld = master.FmuTld(inst.slave, fmu.vr)
        try:
            rec = master.run(st, tld, dt, duration, record_every=every, progress=progress)
        except master.TldStepFailed as e:
            raise FmuError(inst.describe(e)) from e
        fluid = inst.value("fluid_inside")
        sigma_bare = None
        noise = noise_of(exc)
        if noise is not None and isinstance(st, structure.Sdof):
            f_lo, f_hi = noise.f_lo, noise.f_hi
            sigma_bare = post.sdof_rms_flat(st.ms, st.cs, st.ks, noise.psd_level(), f_lo, f_hi)[0]
        row.update(summarise(rec, st, skip, sigma_bare, g_free, fluid))
        row["sim_s"] = master.steps_for(duration, dt) * dt
        if keep_history:
            hist = rec
    except (ValueError, FmuError, master.Diverged, OSError) as e:
        row["status"], row["error"] = "error", f"{type(e).__name__}: {e}"
    finally:
        if inst is not None:
            inst.close()
    row["wall_s"] = time.perf_counter() - t0
    if row.get("sim_s"):
        row["sim_per_wall"] = row["sim_s"] / row["wall_s"]
    return row, hist
