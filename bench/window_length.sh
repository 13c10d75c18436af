#!/usr/bin/env bash
# How long must the averaging window be? From one trajectory with a recorded steady state, analyses
# the windows [t_s, t_s + W] for growing W and prints <Q_p>, <n_pl>, layer thickness and mean bulk
# velocity with their block-averaging errors, and each mean's deviation from the longest window's.
#   bash bench/window_length.sh RUN.h5 OUT_DIR ["W1 W2 ..." (tau; default "5 10 20 50 100 200")]
# Environment: BUILD (build), CONTACTS (1: also count contacts, needed for n_pl; slower).
# Writes OUT_DIR/window_length.csv and, with xvfb-run or a display, OUT_DIR/window_length.png.
set -euo pipefail
cd "$(dirname "$0")/.."
run=$1
out=$2
windows=${3:-"5 10 20 50 100 200"}
build=${BUILD:-build}
pf=$build/apps/powderflow
mkdir -p "$out"
t_s=$("$pf" info "$run" | sed -nE 's/^steady state: reached at t = ([0-9.e+-]+) tau.*/\1/p')
[ -n "$t_s" ] || { echo "$run: no steady state recorded (powderflow info)" >&2; exit 1; }
contacts=""
[ "${CONTACTS:-1}" = 1 ] && contacts=--contacts
csv=$out/window_length.csv
echo "window_tau,frames,travel_d_p,flow_rate,flow_rate_err,n_pl,n_pl_err,thickness,thickness_err,v_bulk,v_bulk_err" > "$csv"
for w in $windows; do
  dir=$out/w$w
  "$pf" analyze "$run" --out "$dir" --force --from "$t_s" --to "$(awk -v a="$t_s" -v b="$w" 'BEGIN{print a + b}')" \
    $contacts > /dev/null
  python3 - "$dir/summary.json" "$w" >> "$csv" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
def m(*path):
    v = s
    for k in path:
        v = v.get(k, {}) if isinstance(v, dict) else {}
    return (v.get("mean", float("nan")), v.get("std_error", float("nan"))) if isinstance(v, dict) else (float("nan"),) * 2
q = m("flow", "flow_rate_bulk"); n = m("contacts", "n_pl"); h = m("flow", "thickness"); v = m("flow", "mean_velocity_bulk")
w = s["window"]
print(",".join(str(x) for x in [sys.argv[2], w["frames_in_window"], w.get("travel_d_p", float("nan")), *q, *n, *h, *v]))
PY
done
python3 - "$csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
ref = rows[-1]
print(f"{'W (tau)':>8} {'frames':>7} {'travel':>8} {'<Q_p>':>18} {'dev':>7} {'<n_pl>':>18} {'thickness':>16} {'<v_x>':>16}")
for r in rows:
    f = lambda k: float(r[k])
    dev = f("flow_rate") / float(ref["flow_rate"]) - 1
    print(f"{r['window_tau']:>8} {r['frames']:>7} {f('travel_d_p'):8.0f} {f('flow_rate'):9.4g} ± {f('flow_rate_err'):<6.2g} {dev:+7.3f}"
          f" {f('n_pl'):9.4g} ± {f('n_pl_err'):<6.2g} {f('thickness'):7.3g} ± {f('thickness_err'):<6.2g} {f('v_bulk'):7.3g} ± {f('v_bulk_err'):<6.2g}")
PY
chart=$build/bench/bench_perf_chart
if [ -x "$chart" ]; then
  awk -F, 'NR > 1 {print "Q_p", log($1)/log(10), $4, $5}' "$csv" > "$out/window_length.dat"
  runner=""
  [ -n "${DISPLAY:-}" ] || runner="xvfb-run -a"
  $runner "$chart" "$out/window_length.png" "Mean bulk flow rate against averaging window (error: block SE)" \
    "log10 window after steady state (tau)" "<Q_p> (d_p^3/tau)" "$out/window_length.dat" && echo "wrote $out/window_length.png"
fi
