"""Parameter studies of TunedLiquidDamper.fmu on Dask.

A study (:mod:`tld_studies.study`, a TOML file) is a list or grid of structure–TLD
co-simulations; :func:`run_study` runs each case as one Dask task driving one FMU instance through
FMPy with the staggered master (:mod:`tld_studies.master`), writes each finished case at once
(:mod:`tld_studies.store`), skips finished cases on a re-run and returns the tidy table.
Command line: ``python -m tld_studies run STUDY.toml --out DIR [--scheduler ADDR] [--workers N]``.
"""

__version__ = "0.1.0"

from .case import RUN_COLUMNS, run_case  # noqa: E402
from .runner import deterministic, run_study  # noqa: E402
from .study import Study, case_key, load  # noqa: E402

__all__ = ["RUN_COLUMNS", "Study", "case_key", "deterministic", "load", "run_case", "run_study", "__version__"]
