"""A study file (TOML): a base case, a grid and/or a list of cases; each case is one
structure–TLD co-simulation, the schema of a ``tld cosim`` scene::

    name = "smoke"
    sigma_ref = 52.4            # optional: adds the column Lambda = excitation.sigma / sigma_ref
    history = false             # write each case's time history (histories/KEY.csv.gz)

    [base]                      # every case starts from this
    duration = 10.0             # simulated s (record length)
    record_dt = 0.05            # recorded interval, s
    skip = 2.0                  # s skipped by RMS and peaks (default 15 % of the duration)
    # comm_step = 1e-3          # communication step, s (default: the FMU's effective dt, preset applied)
    [base.structure]            # kind = "sdof" (ms, cs, ks, x0, v0) or "pendulum" (m, lp | f_hz, zeta, small_angle, theta0, g)
    [base.excitation]           # kind = none | noise (sigma, seed, f_lo, f_hi, period, fs) | transient | sine | chirp
    [base.tld]                  # FMU parameters by name: L b h H ceiling screens Cl Cm dp h_dp dt rho nu g scene preset

    [grid]                      # cartesian product of the axes, in file order (the last varies fastest)
    "excitation.sigma" = [13.1, 52.4]                  # a dotted path: the values set that field
    freeboard = [{ tld = { ceiling = false } },        # any other name: each value is a table merged
                 { tld = { ceiling = true, H = 0.131 } }]   # into the case (several fields at once)

    [[cases]]                   # and/or explicit cases, each merged onto base (and crossed with the grid)

    [[plot]]                    # study plots: y against x, one line per value of series
    x = "Lambda"
    y = "zeta_eff"
    series = "G_over_h"

A case's key is a hash of its inputs (the merged case table) and the FMU's GUID: the results of a
case are found again by key whatever the order or the other cases of the study.
"""

import copy
import dataclasses
import hashlib
import itertools
import json
import os

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

CASE_FIELDS = ("duration", "record_dt", "skip", "comm_step", "structure", "excitation", "tld")
STUDY_FIELDS = ("name", "description", "sigma_ref", "history", "fmu", "base", "grid", "cases", "plot")


@dataclasses.dataclass
class Study:
    """A loaded study: its cases (merged tables, in order) and its options."""

    name: str
    cases: list
    sigma_ref: float = None
    history: bool = False
    fmu: str = None
    plots: list = dataclasses.field(default_factory=list)
    description: str = ""
    path: str = None


def merge(a, b):
    """Deep merge of table ``b`` onto a copy of ``a`` (``b`` wins)."""
    out = copy.deepcopy(a)
    for k, v in b.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def set_path(case, dotted, value):
    """Set ``case[a][b]… = value`` for a dotted path ``a.b…``."""
    *head, last = dotted.split(".")
    d = case
    for k in head:
        d = d.setdefault(k, {})
    d[last] = value


def _axis_points(name, values):
    if not isinstance(values, list) or not values:
        raise ValueError(f"grid.{name}: must be a non-empty list")
    if "." in name or name in CASE_FIELDS:
        return [("path", name, v) for v in values]
    for v in values:
        if not isinstance(v, dict):
            raise ValueError(f"grid.{name}: values of a named axis must be tables (got {v!r}); "
                             f"use a dotted path such as \"excitation.sigma\" for single fields")
    return [("table", name, v) for v in values]


def expand(doc):
    """The list of cases of a parsed study document (base × cases × grid)."""
    base = doc.get("base", {})
    listed = doc.get("cases") or [{}]
    axes = [_axis_points(k, v) for k, v in doc.get("grid", {}).items()]
    cases = []
    for c in listed:
        for combo in itertools.product(*axes) if axes else [()]:
            case = merge(base, c)
            for kind, name, v in combo:
                if kind == "path":
                    set_path(case, name, copy.deepcopy(v))
                else:
                    case = merge(case, v)
            cases.append(case)
    return cases


def validate_case(case):
    """Problems with a case's shape (unknown top-level fields, missing duration), as strings."""
    problems = [f"{k}: unknown case field (known: {', '.join(CASE_FIELDS)})" for k in case if k not in CASE_FIELDS]
    if not isinstance(case.get("duration"), (int, float)) or isinstance(case.get("duration"), bool):
        problems.append("duration: missing or not a number (simulated seconds)")
    for k in ("structure", "excitation", "tld"):
        if k in case and not isinstance(case[k], dict):
            problems.append(f"{k}: must be a table")
    return problems


def parse_override(text):
    """``"base.duration=10"`` → ``("base.duration", 10.0)``; the value is read as TOML (a bare
    word that is not TOML is taken as a string)."""
    path, sep, value = text.partition("=")
    if not sep or not path.strip():
        raise ValueError(f"--set {text!r}: expected PATH=VALUE, e.g. base.duration=10")
    try:
        v = tomllib.loads(f"v = {value.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        v = value.strip()
    return path.strip(), v


def load(path, overrides=(), select=None):
    """Read a study file; :class:`ValueError` naming every problem. ``overrides``: ``PATH=VALUE``
    strings applied to the document first (e.g. ``base.tld.preset=standard``); ``select``: indices
    of the cases to keep (a case keeps its key: the key depends only on its inputs)."""
    with open(path, "rb") as f:
        doc = tomllib.load(f)
    problems = [f"{k}: unknown study field (known: {', '.join(STUDY_FIELDS)})" for k in doc if k not in STUDY_FIELDS]
    for o in overrides:
        try:
            set_path(doc, *parse_override(o))
        except ValueError as e:
            problems.append(str(e))
    cases = []
    try:
        cases = expand(doc)
    except ValueError as e:
        problems.append(str(e))
    if select is not None:
        bad = [i for i in select if not 0 <= i < len(cases)]
        problems += [f"--cases: no case {i} (the study has {len(cases)})" for i in bad]
        cases = [cases[i] for i in select if 0 <= i < len(cases)]
    for i, c in enumerate(cases):
        problems += [f"case {i}: {p}" for p in validate_case(c)]
    plots = doc.get("plot", [])
    if isinstance(plots, dict):
        plots = [plots]
    for i, p in enumerate(plots):
        for k in ("x", "y"):
            if k not in p:
                problems.append(f"plot[{i}].{k}: missing")
    if problems:
        raise ValueError(f"{path}: " + "; ".join(problems))
    fmu = doc.get("fmu")
    if fmu is not None and not os.path.isabs(fmu):
        fmu = os.path.join(os.path.dirname(os.path.abspath(path)), fmu)
    return Study(name=doc.get("name", os.path.splitext(os.path.basename(path))[0]), cases=cases,
                 sigma_ref=doc.get("sigma_ref"), history=bool(doc.get("history", False)), fmu=fmu,
                 plots=plots, description=doc.get("description", ""), path=os.fspath(path))


def case_key(case, guid):
    """16 hex digits of the SHA-256 of the case's canonical JSON and the FMU's GUID."""
    text = json.dumps({"case": case, "fmu_guid": guid}, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def flatten(case, prefix=""):
    """``{"structure.ms": 4480.0, …}`` of a nested case table."""
    out = {}
    for k, v in case.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten(v, name + "."))
        else:
            out[name] = v
    return out
