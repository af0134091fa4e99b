#!/usr/bin/env python3
"""The fluid's volume behaviour where it enters a porous solid, from the CSV
frames of `sph run --format csv` (one directory per run).

Per frame: the time; the mean free-surface height of the pools (fluid
particles with |x| > XMIN, binned into columns of 2r in x and z: the highest
particle of each column plus r, averaged over the columns); the fluid's
occupied volume `sum of alpha V0` (alpha = free_fraction where the run has
it, else 1) and the absorbed volume `sum of beta V0`, in m^3.

    scripts/pool_volume.py --radius R --xmin X --out FILE.csv --svg FILE.svg \
        LABEL=DIR [LABEL=DIR ...]
"""
import argparse
import csv
import glob
import math
import os


def frame_rows(path):
    with open(path, newline="") as f:
        yield from csv.DictReader(f)


def measure(path, r, xmin):
    v0 = (2 * r) ** 3
    top = {}
    occupied = absorbed = 0.0
    time = None
    for row in frame_rows(path):
        if row["phase"] != "fluid":
            continue
        time = float(row["time"])
        alpha = float(row["free_fraction"]) if row.get("free_fraction") else 1.0
        beta = float(row["absorbed_fraction"]) if row.get("absorbed_fraction") else 0.0
        occupied += alpha * v0
        absorbed += beta * v0
        x, y, z = float(row["x"]), float(row["y"]), float(row["z"])
        if abs(x) > xmin:
            key = (math.floor(x / (2 * r)), math.floor(z / (2 * r)))
            top[key] = max(top.get(key, -math.inf), y)
    height = sum(top.values()) / len(top) + r if top else float("nan")
    return time, height, occupied, absorbed


def svg(series, path, key, label):
    """A line chart of `key` over time for each run."""
    w, h, pad = 640, 360, 56
    points = [(t, v[key]) for _, rows in series for t, v in rows]
    t0, t1 = min(p[0] for p in points), max(p[0] for p in points)
    v0, v1 = min(p[1] for p in points), max(p[1] for p in points)
    span = (v1 - v0) or 1.0
    v0, v1 = v0 - 0.05 * span, v1 + 0.05 * span
    sx = lambda t: pad + (w - 2 * pad) * (t - t0) / ((t1 - t0) or 1.0)
    sy = lambda v: h - pad - (h - 2 * pad) * (v - v0) / (v1 - v0)
    colors = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"]
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
        f'<rect width="{w}" height="{h}" fill="white"/>',
        f'<line x1="{pad}" y1="{h - pad}" x2="{w - pad}" y2="{h - pad}" stroke="black"/>',
        f'<line x1="{pad}" y1="{pad}" x2="{pad}" y2="{h - pad}" stroke="black"/>',
        f'<text x="{w / 2}" y="{h - 16}" text-anchor="middle">t (s)</text>',
        f'<text x="16" y="{h / 2}" transform="rotate(-90 16 {h / 2})" text-anchor="middle">{label}</text>',
    ]
    for k in range(5):
        t = t0 + (t1 - t0) * k / 4
        v = v0 + (v1 - v0) * k / 4
        out.append(f'<text x="{sx(t)}" y="{h - pad + 16}" text-anchor="middle">{t:.2f}</text>')
        out.append(f'<text x="{pad - 6}" y="{sy(v) + 4}" text-anchor="end">{v:.4g}</text>')
    for i, (name, rows) in enumerate(series):
        c = colors[i % len(colors)]
        pts = " ".join(f"{sx(t):.1f},{sy(v[key]):.1f}" for t, v in rows)
        out.append(f'<polyline points="{pts}" fill="none" stroke="{c}" stroke-width="2"/>')
        out.append(f'<text x="{w - pad - 150}" y="{pad + 16 * (i + 1)}" fill="{c}">{name}</text>')
    out.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--radius", type=float, required=True)
    p.add_argument("--xmin", type=float, default=0.6)
    p.add_argument("--out", required=True)
    p.add_argument("--svg")
    p.add_argument("runs", nargs="+")
    a = p.parse_args()
    series = []
    for run in a.runs:
        name, directory = run.split("=", 1)
        rows = []
        for frame in sorted(glob.glob(os.path.join(directory, "frame_*.csv"))):
            t, height, occupied, absorbed = measure(frame, a.radius, a.xmin)
            rows.append((t, {"height": height, "occupied": occupied, "absorbed": absorbed}))
        series.append((name, rows))
    with open(a.out, "w") as f:
        f.write("run,time,pool_height_m,occupied_volume_m3,absorbed_volume_m3\n")
        for name, rows in series:
            for t, v in rows:
                f.write(f"{name},{t:.4f},{v['height']:.5f},{v['occupied']:.6f},{v['absorbed']:.6f}\n")
    if a.svg:
        svg(series, a.svg, "height", "mean pool surface height (m)")


if __name__ == "__main__":
    main()
