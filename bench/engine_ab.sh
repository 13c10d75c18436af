#!/usr/bin/env bash
# Two builds of bench_engine_steps against each other from the same state, interleaved
# (docs/performance.md, "Rebuilds in a fast flow"):
#   bash bench/engine_ab.sh OLD_BENCH NEW_BENCH SCENE STATE [STEPS] [ROUNDS] [THREADS]
#   (defaults: 1000 steps, 5 rounds, 1 thread). STATE is a settled state or a checkpoint
#   (NAME.h5: a flowing state, contact history included).
# Each round runs OLD then NEW; prints every run's line, then the median seconds of each and the
# median of the per-round ratios old/new. On a shared machine the rounds spread; the ratio of
# neighbours in time is steadier than either median.
set -euo pipefail
[ $# -ge 4 ] || { sed -n 2,9p "$0"; exit 2; }
old=$1 new=$2 scene=$3 state=$4 steps=${5:-1000} rounds=${6:-5} threads=${7:-1}
for f in "$old" "$new"; do [ -x "$f" ] || { echo "engine_ab.sh: $f is not an executable" >&2; exit 2; }; done
log=$(mktemp)
trap 'rm -f "$log"' EXIT
echo "# $(date -u +%Y-%m-%dT%H:%MZ) $(uname -n), load $(cut -d' ' -f1-3 /proc/loadavg); $steps steps, $threads thread(s)"
for r in $(seq 1 "$rounds"); do
  for which in old new; do
    bin=$old
    [ "$which" = new ] && bin=$new
    line=$("$bin" run "$scene" "$state" "$steps" "$threads" | grep '^powderflow')
    echo "round=$r $which $line"
    echo "$r $which $(sed -E 's/.*seconds=([0-9.]+).*/\1/' <<<"$line")" >> "$log"
  done
done
python3 - "$log" <<'PY'
import statistics, sys
runs = {}
for line in open(sys.argv[1]):
    r, which, seconds = line.split()
    runs.setdefault(r, {})[which] = float(seconds)
old = [v["old"] for v in runs.values()]
new = [v["new"] for v in runs.values()]
ratios = [v["old"] / v["new"] for v in runs.values()]
print(f"median seconds: old {statistics.median(old):.3f}, new {statistics.median(new):.3f}; "
      f"old/new per round {' '.join(f'{x:.2f}' for x in ratios)}; median {statistics.median(ratios):.2f}")
PY
