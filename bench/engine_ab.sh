#!/usr/bin/env bash
# Builds of bench_engine_steps against each other from the same state, interleaved
# (docs/performance.md, "Rebuilds in a fast flow"):
#   bash bench/engine_ab.sh SCENE STATE STEPS ROUNDS THREADS REFERENCE_BENCH OTHER_BENCH...
#   STATE is a settled state or a checkpoint (NAME.h5: a flowing state, contact history
#   included; its scene is printed by `powderflow info NAME.h5`).
# Each round runs every build once, in the order given; prints every run's line, then per build
# the median seconds and the per-round ratios reference/build with their median. On a shared
# machine the rounds spread; the ratio of neighbours in time is steadier than either median.
set -euo pipefail
[ $# -ge 7 ] || { sed -n 2,9p "$0"; exit 2; }
scene=$1 state=$2 steps=$3 rounds=$4 threads=$5
shift 5
for f in "$@"; do [ -x "$f" ] || { echo "engine_ab.sh: $f is not an executable" >&2; exit 2; }; done
log=$(mktemp)
trap 'rm -f "$log"' EXIT
echo "# $(date -u +%Y-%m-%dT%H:%MZ) $(uname -n), load $(cut -d' ' -f1-3 /proc/loadavg); $steps steps, $threads thread(s)"
for r in $(seq 1 "$rounds"); do
  for bin in "$@"; do
    line=$("$bin" run "$scene" "$state" "$steps" "$threads" | grep '^powderflow')
    echo "round=$r $bin $line"
    echo "$r $bin $(sed -E 's/.*seconds=([0-9.]+).*/\1/' <<<"$line")" >> "$log"
  done
done
python3 - "$log" "$@" <<'PY'
import statistics, sys
runs = {}
for line in open(sys.argv[1]):
    r, name, seconds = line.split()
    runs.setdefault(name, {})[r] = float(seconds)
reference = runs[sys.argv[2]]
for name in sys.argv[2:]:
    times = runs[name]
    ratios = [reference[r] / times[r] for r in times]
    print(f"{name}: median {statistics.median(times.values()):.3f} s; reference/this per round "
          f"{' '.join(f'{x:.2f}' for x in ratios)}; median {statistics.median(ratios):.2f}")
PY
