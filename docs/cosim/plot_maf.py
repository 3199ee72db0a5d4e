#!/usr/bin/env python3
"""Plot a `tld demo` maf.csv (every column against f, log y) as a small SVG, 0.4-0.8 Hz.

Usage: python3 docs/cosim/plot_maf.py docs/cosim/maf_900s/maf.csv "title"  (writes maf.svg beside it;
`tld demo` writes the same plot itself as out/demo/maf.svg since 2026-12-14)."""
import csv, math, os, sys

path, title = sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else "squared MAF"
rows = list(csv.reader(open(path)))
head, data = rows[0], [[float(v) for v in r] for r in rows[1:]]
data = [r for r in data if 0.4 <= r[0] <= 0.8]
W, H, L, R, T, B = 760, 440, 70, 250, 30, 50
f0, f1 = 0.4, 0.8
ys = [v for r in data for v in r[1:] if v > 0]
y0, y1 = math.floor(math.log10(min(ys))), math.ceil(math.log10(max(ys)))
X = lambda f: L + (f - f0) / (f1 - f0) * (W - L - R)
Y = lambda v: T + (y1 - math.log10(max(v, 10 ** y0))) / (y1 - y0) * (H - T - B)
out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="12">',
       '<rect width="100%" height="100%" fill="white"/>',
       f'<text x="{L}" y="18" font-size="14">{title}</text>']
for e in range(y0, y1 + 1):
    out.append(f'<line x1="{L}" x2="{W-R}" y1="{Y(10**e):.1f}" y2="{Y(10**e):.1f}" stroke="#ddd"/><text x="{L-5}" y="{Y(10**e)+4:.1f}" text-anchor="end">1e{e}</text>')
for k in range(9):
    f = f0 + k * 0.05
    out.append(f'<line x1="{X(f):.1f}" x2="{X(f):.1f}" y1="{T}" y2="{H-B}" stroke="#eee"/><text x="{X(f):.1f}" y="{H-B+16}" text-anchor="middle">{f:.2f}</text>')
out.append(f'<text x="{(L+W-R)/2}" y="{H-12}" text-anchor="middle">f [Hz]</text>')
out.append(f'<text x="16" y="{(T+H-B)/2}" transform="rotate(-90 16 {(T+H-B)/2})" text-anchor="middle">|H|² [1]</text>')
colors = ["#1f77b4", "#d62728", "#7f7f7f", "#2ca02c", "#9467bd"]
for c in range(1, len(head)):
    pts = " ".join(f"{X(r[0]):.1f},{Y(r[c]):.1f}" for r in data if r[c] > 0)
    out.append(f'<polyline fill="none" stroke="{colors[c-1]}" stroke-width="1.6" points="{pts}"/>')
    out.append(f'<line x1="{W-R+10}" x2="{W-R+30}" y1="{T+20*c}" y2="{T+20*c}" stroke="{colors[c-1]}" stroke-width="2"/><text x="{W-R+35}" y="{T+20*c+4}">{head[c]}</text>')
out.append("</svg>")
open(os.path.join(os.path.dirname(path), "maf.svg"), "w").write("\n".join(out) + "\n")
