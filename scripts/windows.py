#!/usr/bin/env python3
"""One line of means per time window of a trajectory, for watching a long run.

    python3 scripts/windows.py [--q0 29.4] [--ql0 52.4] RUN.h5 T0 T1 T2 ...

For each window [T0,T1], [T1,T2], ... (tau of flow) runs `powderflow analyze
RUN.h5 --from A --to B` (it reads a trajectory still being written) and prints
the window's means: the bulk flow rate Q_p and the layer read as solid Q_layer
(with their ratios to the dry references --q0 and --ql0: the rough bed's by
default, docs/results/rough-bed), the layer thickness, the contact counts, the
mean coverage, free and fallen lubricant, the slip at the bed over the surface
velocity, the bulk's mean velocity and its least-squares slope (the
acceleration, d_p/tau^2) over the window's instants, and, where the trajectory
records them, the drain-plane crossings so far at the window's end (crossed=;
with bed.drain = recycle, the particles re-entered above the flow). The windows files of
docs/results/rough-bed (windows-session*.txt) are its output.
POWDERFLOW names the program (default build/apps/powderflow of this checkout).
"""
import argparse
import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def mean(section, key):
    return section[key]["mean"]


def slope(times, values):
    n = len(times)
    tm, vm = sum(times) / n, sum(values) / n
    var = sum((t - tm) ** 2 for t in times)
    return sum((t - tm) * (v - vm) for t, v in zip(times, values)) / var if var > 0 else 0.0


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--q0", type=float, default=29.4, help="dry Q_p reference (d_p^3/tau)")
    parser.add_argument("--ql0", type=float, default=52.4, help="dry Q_layer reference (d_p^3/tau)")
    parser.add_argument("run", help="trajectory (H5MD)")
    parser.add_argument("edges", type=float, nargs="+", help="window edges, tau of flow, increasing")
    args = parser.parse_args()
    if len(args.edges) < 2:
        sys.exit("windows: give at least two edges (one window)")
    if any(b <= a for a, b in zip(args.edges, args.edges[1:])):
        sys.exit(f"windows: edges must increase, got {args.edges}")
    if not os.path.exists(args.run):
        sys.exit(f"windows: {args.run}: not found")
    program = os.environ.get("POWDERFLOW", os.path.join(ROOT, "build", "apps", "powderflow"))
    scratch = tempfile.mkdtemp(prefix="windows_")
    try:
        for a, b in zip(args.edges, args.edges[1:]):
            out = os.path.join(scratch, f"{a}_{b}")
            done = subprocess.run([program, "analyze", args.run, "--from", repr(a), "--to", repr(b),
                                   "-o", out, "--force"], capture_output=True, text=True)
            if done.returncode != 0:
                sys.exit(f"windows: [{a:g},{b:g}]: {program} analyze failed:\n{done.stderr.strip()}")
            with open(os.path.join(out, "summary.json")) as f:
                j = json.load(f)
            with open(os.path.join(out, "instants.csv")) as f:
                rows = list(csv.DictReader(f))
            t = [float(r["time"]) for r in rows]
            v = [float(r["mean_velocity_bulk"]) for r in rows]
            flow, contacts, coverage = j["flow"], j["contacts"], j["coverage"]
            q, ql = mean(flow, "flow_rate_bulk"), mean(flow, "flow_rate_layer")
            print(f"[{a:g},{b:g}] n={len(t)} Q_p={q:.1f} ({q / args.q0:.2f}x) "
                  f"Q_layer={ql:.1f} ({ql / args.ql0:.2f}x) thick={mean(flow, 'thickness'):.2f} "
                  f"n_pp={mean(contacts, 'n_pp'):.1f} n_pl={mean(contacts, 'n_pl'):.0f} "
                  f"n_ll={mean(contacts, 'n_ll'):.0f} n_pb={mean(contacts, 'n_pb'):.1f} "
                  f"n_lb={mean(contacts, 'n_lb'):.0f} cov={coverage['mean']['mean']:.3f} "
                  f"free={coverage['free_lubricant']['mean']:.0f} fallen={j['fallen']['mean']:.0f} "
                  f"vb/vs={mean(flow, 'slip_velocity') / mean(flow, 'surface_velocity'):.3f} "
                  f"v_mean={sum(v) / len(v):.2f} a={slope(t, v):.3f} "
                  f"KEr={j['kinetic_energy']['rotational']['mean']:.0f}"
                  + (f" crossed={float(rows[-1]['drain_crossings']):.0f}" if "drain_crossings" in rows[0] else ""),
                  flush=True)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    main()
