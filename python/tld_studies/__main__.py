"""Command line: ``python -m tld_studies run STUDY.toml --out DIR [--scheduler ADDR] [--workers N]``
and ``python -m tld_studies report STUDY.toml --out DIR`` (table and plots of what is finished)."""

import argparse
import sys

from . import load, run_study


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m tld_studies", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run the study's pending cases (finished ones are skipped)")
    r.add_argument("study", help="study file (TOML)")
    r.add_argument("--out", required=True, help="results directory (created; re-use it to resume)")
    r.add_argument("--scheduler", help="address of a running Dask scheduler, e.g. tcp://HOST:8786 "
                   "(default: an embedded LocalCluster)")
    r.add_argument("--workers", type=int, help="embedded cluster: worker processes (default: cores / --threads)")
    r.add_argument("--threads", type=int, help="embedded cluster: solver threads per worker, RAYON_NUM_THREADS (default 1)")
    r.add_argument("--fmu", help="TunedLiquidDamper.fmu (default: the study's fmu, $TLD_FMU, target/fmu/TunedLiquidDamper.fmu)")
    g = r.add_mutually_exclusive_group()
    g.add_argument("--upload", dest="upload", action="store_true", default=None,
                   help="send the FMU to the workers (default with --scheduler)")
    g.add_argument("--shared-fmu", dest="upload", action="store_false",
                   help="the FMU path is visible to every worker (shared file system): do not upload")
    r.add_argument("--history", action="store_true", default=None, help="write each case's time history")
    r.add_argument("--retry-errors", action="store_true", help="run the cases recorded as errors again")
    r.add_argument("--retries", type=int, default=2, help="Dask retries of a task that raised (default 2)")
    r.add_argument("--dashboard", default=":8787", help="embedded cluster: dashboard address (default :8787)")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    rep = sub.add_parser("report", help="write the table and plots of the finished cases (runs nothing)")
    rep.add_argument("study")
    rep.add_argument("--out", required=True)
    rep.add_argument("--fmu")
    for q in (r, rep):
        q.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                       help="override a field of the study file, e.g. base.duration=10 or base.tld.preset=standard (repeatable)")
        q.add_argument("--cases", help="only these cases, by position in the study: e.g. 0,5,62")
    a = p.parse_args(argv)
    try:
        select = [int(x) for x in a.cases.split(",")] if a.cases else None
        study = load(a.study, overrides=a.set, select=select)
        if a.command == "report":
            from .fmu import FmuFile
            from .runner import plots, resolve_fmu, study_table
            from .store import Store
            from .study import case_key

            guid = FmuFile(resolve_fmu(a.fmu, study)).guid
            store = Store(a.out)
            table = study_table(store, [case_key(c, guid) for c in study.cases], study)
            print(store.write_table(table))
            for path in plots.write_study_plots(table, study, store.out):
                print(path)
            return 0
        table = run_study(study, a.out, scheduler=a.scheduler, workers=a.workers, threads=a.threads, fmu=a.fmu,
                          upload=a.upload, retry_errors=a.retry_errors, history=a.history,
                          progress=not a.no_progress, retries=a.retries, dashboard_address=a.dashboard)
    except (ValueError, FileNotFoundError, RuntimeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0 if len(table) == len(study.cases) else 1


if __name__ == "__main__":
    sys.exit(main())
