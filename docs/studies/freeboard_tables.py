#!/usr/bin/env python3
"""Markdown tables of a freeboard study's results.csv (docs/studies.md): effective damping
(eq. 5.11), the freeboard efficiency ratio eta_FB = zeta_eff(G/h) / zeta_eff(open tank) at the same
force level (eq. 5.12), the RMS displacement over the open tank's, and max |eta| / G; rows G/h,
columns Lambda = sigma_F / sigma_opt. Usage: python docs/studies/freeboard_tables.py RESULTS.csv"""

import math
import sys

import pandas as pd


def pivot(t, value):
    p = t.pivot_table(index="G_over_h", columns="Lambda", values=value)
    return p.sort_index(key=lambda i: [math.inf if math.isinf(v) else v for v in i])


def markdown(p, fmt, title, skip_open=False):
    cols = [f"{c:g}" for c in p.columns]
    out = [f"**{title}**", "", "| G/h \\ Λ | " + " | ".join(cols) + " |", "|---" * (len(cols) + 1) + "|"]
    for g, row in p.iterrows():
        name = "∞ (open)" if math.isinf(g) else f"{g:.2f}"
        cells = ["–" if (v != v or (skip_open and math.isinf(g))) else fmt(v) for v in row]
        out.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def main(path):
    t = pd.read_csv(path)
    t = t[t["status"] == "ok"].copy()
    open_tank = t[t["G_over_h"] == math.inf].set_index("Lambda")
    t["eta_FB"] = t["zeta_eff"] / t["Lambda"].map(open_tank["zeta_eff"])
    t["rms_X_ratio"] = t["rms_X"] / t["Lambda"].map(open_tank["rms_X"])
    print(markdown(pivot(t, "zeta_eff"), lambda v: f"{100 * v:.2f} %", "ζ_eff (eq. 5.11)"), end="\n\n")
    print(markdown(pivot(t, "eta_FB"), lambda v: f"{v:.2f}", "η_FB = ζ_eff / ζ_eff(open tank), eq. 5.12"), end="\n\n")
    print(markdown(pivot(t, "rms_X_ratio"), lambda v: f"{v:.2f}", "RMS X / RMS X of the open tank"), end="\n\n")
    print(markdown(pivot(t, "max_eta_over_G"), lambda v: f"{v:.2f}", "max |η| / G (largest crest or trough of the three probes over the freeboard)", skip_open=True), end="\n\n")
    print(markdown(pivot(t, "wall_s"), lambda v: f"{v:.0f}", "wall s per case"))


if __name__ == "__main__":
    main(sys.argv[1])
