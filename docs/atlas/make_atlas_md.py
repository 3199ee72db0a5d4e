#!/usr/bin/env python3
"""Write docs/atlas.md from docs/atlas/runs.txt and each sweep's log.txt / sweep.csv (run from the repo root)."""
import csv, os, re

rows = []
for line in open("docs/atlas/runs.txt"):
    m = re.match(r"(\S+) x0/L=(\S+) beta=(\S+) duration=(\S+) rc=(\d+) wall=(\d+) s", line)
    if not m or m.group(5) != "0":
        continue
    name, x0l, beta, dur, _, wall = m.groups()
    log = open(f"docs/atlas/{name}/log.txt").read()
    err = dict(re.findall(r"E \(eq. 2.28\) SPH vs mechanical model, (.+?) \[1\]: (\S+)", log))
    with open(f"docs/atlas/{name}/sweep.csv") as f:
        r = list(csv.reader(f))
    hdr, data = r[0], [list(map(float, x)) for x in r[1:]]
    k = hdr.index("Fs_max/(mw w^2 X0) [1]")
    best = max(data, key=lambda d: d[k])
    inside = min(d[hdr.index("fluid_inside_min [1]")] for d in data)
    rows.append((name, x0l, beta, dur, wall, err, best[0], best[k], inside))

scenes = {
    "love2010_L1524_hL0183": "Love & Tait (2010): L = 1.524 m, screens 0.25/0.50/0.75 L, Cl = 1.63, h/L = 0.183",
    "t3_hL0123": "Love & Tait (2010) / Tait et al. (2005): L = 0.966 m (T3), screens 0.40/0.60 L, Cl = 2.16, h/L = 0.123",
    "love2013_hL0050": "Love & Tait (2013): L = 0.966 m, screens 0.40/0.60 L, Cl = 2.16, h/L = 0.050",
    "love2013_hL0100": "Love & Tait (2013): h/L = 0.100",
    "love2013_hL0150": "Love & Tait (2013): h/L = 0.150",
    "love2013_hL0200": "Love & Tait (2013): h/L = 0.200",
    "love2013_hL0250": "Love & Tait (2013): h/L = 0.250",
}
HEADER = """# Frequency-response atlas (thesis Table 2.1)

SPH frequency sweeps (`tld sweep`) beside the linear equivalent mechanical model (`tld mech`; Tait 2008,
eq. 6.29, ζ = ζ_w + ζ_eq(X) with the amplitude iteration; [model.md](model.md#linear-equivalent-mechanical-model)):
validation V6. Base motion X0 sin(β ω1 t), ω1 from eq. 2.24; wave height at 0.05 L over h; forces over
m_w ω² X0 (eq. 2.27); sloshing force F_s = Fx + m_w ax (water force minus the rigid-liquid inertia
−m_w ax). Per-cycle max/min averaged over the last half of each run, 5 Hz zero-phase low-pass (thesis
§2.4). E = eq. 2.28 (square-root form) SPH against the mechanical model at the SPH frequencies — **a
model-against-model difference, not a validation against experiment** (the thesis's measured curves
are not in this repository).

Resolution: `draft` spacing dp = 0.01 m with dt = 1e-3 s, except h/L = 0.250 and the 1.524 m tank
(dt = 5e-4 s: 1 ms exceeds the long-wave limit 0.1 h/√(g h) at those depths, which the scene
validation rejects); the thesis used dp = 0.007 m, dt = 5e-4 s, 120 s per frequency. The runs here
are short (25–30 s, ~14–16 cycles at T3): the screen-damped transient (τ = 1/(ζ ω1) ≈ 5–10 s) is
mostly, not fully, gone in the averaged half.

Reproduce: `cargo build --release && bash docs/atlas/run_atlas.sh [NAME...]` (names as in
`docs/atlas/runs.txt`; T3 and the last three with the defaults 7 × 30 s, the others
`BETA=0.9:1.1:5 DUR=25`), `bash docs/atlas/run_mech.sh`, then `python3 docs/atlas/make_atlas_md.py`.
All seven ran with the current solver (the explicit scheme with its volume hold, the equilibrium
start of 8 s with the hold, zeroed gauges), with `RAYON_NUM_THREADS=1`.

Wall times: one thread on the 2-core AMD EPYC VM with the other core loaded by other jobs, one
sweep after the other in the order h/L = 0.100, 0.150, 0.050, 0.200, 0.250, the 1.524 m tank (T3
separately); upper bounds, not the cost on a quiet machine (see [performance.md](performance.md)).
"""
out = HEADER.split("\n") + ["## SPH sweeps", "",
"| case | X0/L | β points | s per β | wall [s] | peak Fs/(m_w ω² X0) at β | E η_max | E η_min | E F_w,max | E F_s,max | fluid inside (min) | plot |",
"|---|---|---|---|---|---|---|---|---|---|---|---|"]
def png(name):
    return f" · [png](atlas/{name}/sweep.png)" if os.path.exists(f"docs/atlas/{name}/sweep.png") else ""
for name, x0l, beta, dur, wall, err, bb, fs, inside in rows:
    scene = name.rsplit("_X", 1)[0]
    e = lambda key: err.get(key, "–")
    out.append(f"| {scenes.get(scene, scene)} | {x0l} | {beta} | {dur} | {wall} | {fs:.2f} at {bb:.3f} | {e('eta_max/h')} | {e('eta_min/h')} | {e('Fw_max/(mw w^2 X0)')} | {e('Fs_max/(mw w^2 X0)')} | {inside:.4f} | [svg](atlas/{name}/sweep.svg){png(name)} · [csv](atlas/{name}/sweep.csv) |")
done = {r[0].rsplit('_X', 1)[0] for r in rows}
missing = [s for s in scenes if s not in done]
out += [""] + (["Not run yet: " + ", ".join(f"`{s}`" for s in missing) + "."] if missing else []) + ["",
"## Mechanical model, every Table 2.1 configuration and amplitude", "",
"`tld mech` with 3 odd modes, β = 0.8–1.2 (`docs/atlas/mech/<case>_X<X0/L>/mech.{csv,svg,png}`):", ""]
for d in sorted(os.listdir("docs/atlas/mech")):
    out.append(f"* `{d}`: [svg](atlas/mech/{d}/mech.svg) · [png](atlas/mech/{d}/mech.png) · [csv](atlas/mech/{d}/mech.csv)")
open("docs/atlas.md", "w").write("\n".join(out) + "\n")
print("wrote docs/atlas.md with", len(rows), "sweeps")
