#!/usr/bin/env python3
"""The two readings of the paper's flow rate, side by side, as a Markdown table.

    python3 scripts/flow_readings.py REFERENCE_DIR DIR...

REFERENCE and each DIR are `powderflow analyze` folders (their summary.json);
REFERENCE is the first row. Columns: the bulk's
solid flux Q_p and its ratio to REFERENCE's, the layer read as solid Q_layer
(docs/analysis.md "Bulk flow rate") and its ratio, the thickness h, phi_ref, the
surface velocity and the bulk's acceleration. Ratio errors combine both
standard errors (independent runs).
"""
import json
import math
import os
import sys


def summary(folder):
    path = os.path.join(folder, "summary.json")
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        sys.exit(f"flow_readings: {path}: {e}")


def estimate(doc, key, folder):
    entry = doc["flow"].get(key)
    if entry is None:
        sys.exit(f"flow_readings: {folder}/summary.json: no flow.{key} (analysed before it existed?)")
    return entry["mean"], entry["std_error"]


def ratio(a, b):
    r = a[0] / b[0]
    return r, abs(r) * math.hypot(a[1] / a[0], b[1] / b[0])


def main(argv):
    if len(argv) < 2:
        sys.exit(__doc__)
    ref = summary(argv[0])
    q0, l0 = estimate(ref, "flow_rate_bulk", argv[0]), estimate(ref, "flow_rate_layer", argv[0])
    print("| analysis | window (τ) | Q_p | Q_p/Q_p0 | Q_layer | Q_layer/Q_layer0 | h (d_p) | φ_ref | v_s | a (d_p/τ²) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for folder in [argv[0]] + [d for d in argv[1:] if d != argv[0]]:
        doc = summary(folder)
        q, l = estimate(doc, "flow_rate_bulk", folder), estimate(doc, "flow_rate_layer", folder)
        # The reference is 1 by definition.
        rq, rl = ((1.0, 0.0), (1.0, 0.0)) if folder == argv[0] else (ratio(q, q0), ratio(l, l0))
        w, f = doc["window"], doc["flow"]
        a = f["acceleration_bulk"]
        print(f"| {os.path.basename(os.path.normpath(folder))} | {w['from_time']:.1f}–{w['to_time']:.1f} "
              f"| {q[0]:.1f} ± {q[1]:.1f} | {rq[0]:.2f} ± {rq[1]:.2f} | {l[0]:.1f} ± {l[1]:.1f} "
              f"| {rl[0]:.2f} ± {rl[1]:.2f} | {f['thickness']['mean']:.2f} | {f['phi_reference']['mean']:.3f} "
              f"| {f['surface_velocity']['mean']:.2f} | {a['slope']:.4f} ± {a['std_error']:.4f} |")


if __name__ == "__main__":
    main(sys.argv[1:])
