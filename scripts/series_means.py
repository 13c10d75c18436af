#!/usr/bin/env python3
"""Means over consecutive time spans of an analysis folder's per-instant series.

    python3 scripts/series_means.py [--width 10] [--lubricant N] DIR

From DIR (a powderflow analyze or merge folder): flow_series.csv (Q_p, layer
thickness), coverage_series.csv (mean coverage, free lubricant; divided by N,
the run's lubricant count, when given) and instants.csv (n_pp, n_pl, the bulk's mean
velocity, and the slip at the bed over the surface velocity where the analysis has it), in means
over spans WIDTH tau long from the first instant — the rule of the sweep
report's series charts (analysis::time_bin_means). Prints a Markdown table.
Used for the cohesion scan in docs/results/nr50-cohesion-scan.
"""
import argparse
import csv
import math
import sys


def column(path, name):
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        sys.exit(f"series_means: {path}: {e.strerror}")
    if not rows or name not in rows[0] or "time" not in rows[0]:
        sys.exit(f"series_means: {path}: expected columns time and {name}")
    try:
        return [(float(r["time"]), float(r[name])) for r in rows]
    except ValueError as e:
        sys.exit(f"series_means: {path}: column {name}: {e}")


def optional_ratio(path, num, den):
    """num / den per instant, [] when the file lacks num (analyses older than it)."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or num not in rows[0]:
        return []
    return [(float(r["time"]), float(r[num]) / float(r[den])) for r in rows
            if r[num] not in ("", "nan") and float(r[den]) > 0]


def span_means(series, width):
    t0 = series[0][0]
    spans = {}
    for t, v in series:
        spans.setdefault(math.floor((t - t0) / width), []).append((t, v))
    return [(sum(t for t, _ in s) / len(s), sum(v for _, v in s) / len(s)) for _, s in sorted(spans.items())]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("dir")
    parser.add_argument("--width", type=float, default=10.0)
    parser.add_argument("--lubricant", type=float, default=0.0)
    args = parser.parse_args()
    if not args.width > 0:
        sys.exit("series_means: --width must be > 0")
    d = args.dir
    cols = [
        ("Q_p", column(f"{d}/flow_series.csv", "flow_rate_bulk"), 1.0, 2),
        ("thickness", column(f"{d}/flow_series.csv", "thickness"), 1.0, 2),
        ("coverage", column(f"{d}/coverage_series.csv", "mean"), 1.0, 4),
        ("free lubricant" + (" (fraction)" if args.lubricant > 0 else ""),
         column(f"{d}/coverage_series.csv", "free_lubricant"),
         1.0 / args.lubricant if args.lubricant > 0 else 1.0, 4 if args.lubricant > 0 else 0),
        ("n_pp", column(f"{d}/instants.csv", "n_pp"), 1.0, 1),
        ("n_pl", column(f"{d}/instants.csv", "n_pl"), 1.0, 0),
        ("mean v_x (bulk)", column(f"{d}/instants.csv", "mean_velocity_bulk"), 1.0, 2),
    ]
    slip = optional_ratio(f"{d}/instants.csv", "slip_velocity", "surface_velocity")
    if slip:
        cols.append(("v_b / v_s", slip, 1.0, 3))
    means = [(name, span_means(s, args.width), scale, digits) for name, s, scale, digits in cols]
    print("| t (τ) | " + " | ".join(name for name, _, _, _ in means) + " |")
    print("|---" * (len(means) + 1) + "|")
    for k in range(min(len(m) for _, m, _, _ in means)):
        cells = [f"{v * scale:.{digits}f}" for _, m, scale, digits in means for v in [m[k][1]]]
        print(f"| {means[0][1][k][0]:.1f} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
