#!/usr/bin/env python3
"""Slab means of a packing-fraction profile from powderflow analyze folders.

    python3 scripts/profile_slabs.py [--column phi_lubricant] [--slab 1] DIR...

For each analysis folder: the mean of COLUMN (profiles.csv) over slabs SLAB d_p
thick from the lowest bin, and the profile-weighted mean height. Used for the
window-half comparison in docs/results/sweep-nr0-nr50-nr100-dt4e-5.
"""
import argparse
import csv
import math
import sys


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("dirs", nargs="+")
    parser.add_argument("--column", default="phi_lubricant")
    parser.add_argument("--slab", type=float, default=1.0)
    args = parser.parse_args()
    for d in args.dirs:
        try:
            rows = list(csv.DictReader(open(f"{d}/profiles.csv")))
        except OSError as e:
            sys.exit(f"profile_slabs: {d}/profiles.csv: {e.strerror}")
        if not rows or args.column not in rows[0]:
            sys.exit(f"profile_slabs: {d}/profiles.csv: no column {args.column}")
        z = [float(r["z"]) for r in rows]
        v = [float(r[args.column]) if r[args.column] else 0.0 for r in rows]
        lo = math.floor(min(z) / args.slab) * args.slab
        slabs = {}
        for zi, vi in zip(z, v):
            k = math.floor((zi - lo) / args.slab)
            slabs.setdefault(k, []).append(vi)
        total = sum(v)
        height = sum(zi * vi for zi, vi in zip(z, v)) / total if total > 0 else float("nan")
        print(f"{d}: {args.column} mean height {height:.3f} d_p")
        for k in sorted(slabs):
            values = slabs[k]
            print(f"  z {lo + k * args.slab:5.1f} .. {lo + (k + 1) * args.slab:5.1f}: {sum(values) / len(values):.4f}")


if __name__ == "__main__":
    main()
