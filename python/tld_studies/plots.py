"""Study plots (matplotlib, SVG): for each ``[[plot]]`` of the study, ``y`` against ``x`` with one
line per value of ``series`` (e.g. ζ_eff against Λ for each G/h, as thesis Fig. 5.7); error rows
are left out. Optional keys: ``file`` (name of the SVG), ``title``, ``logx``, ``ylabel``."""

import math
import os

LABELS = {
    "Lambda": "Λ = σ_F / σ_opt",
    "G_over_h": "G/h",
    "zeta_eff": "ζ_eff (eq. 5.11)",
    "rms_X": "RMS X [m]",
    "peak_X": "peak X [m]",
    "max_eta_over_G": "max |η| / G",
    "excitation.sigma": "σ_F [N]",
}


def _fmt(v):
    if isinstance(v, float):
        return "∞" if math.isinf(v) else f"{v:g}"
    return str(v)


def write_study_plots(table, study, out):
    """Write the study's plots into ``out``; returns their paths."""
    if not study.plots:
        return []
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    matplotlib.rcParams["svg.hashsalt"] = "tld-studies"  # the same SVG for the same table

    ok = table[table["status"] == "ok"]
    paths = []
    for spec in study.plots:
        x, y, series = spec["x"], spec["y"], spec.get("series")
        if x not in ok or y not in ok or (series and series not in ok):
            continue
        fig, ax = plt.subplots(figsize=(6.4, 4.4))
        groups = sorted(ok.groupby(series), key=lambda g: g[0]) if series else [(None, ok)]
        for value, g in groups:
            g = g.sort_values(x)
            label = f"{LABELS.get(series, series)} = {_fmt(value)}" if series else None
            ax.plot(g[x], g[y], marker="o", ms=4, label=label)
        ax.set_xlabel(LABELS.get(x, x))
        ax.set_ylabel(spec.get("ylabel", LABELS.get(y, y)))
        if spec.get("logx"):
            ax.set_xscale("log")
        ax.set_title(spec.get("title", study.name))
        ax.grid(True, alpha=0.3)
        if series:
            ax.legend(fontsize=8, ncol=2)
        fig.tight_layout()
        path = os.path.join(out, spec.get("file", f"{y}_vs_{x}.svg"))
        fig.savefig(path, metadata={"Date": None})
        plt.close(fig)
        paths.append(path)
    return paths
