#!/usr/bin/env bash
# Cost per particle-step of powderflow against N_r (docs/performance.md, "Scaling"):
#   bash bench/engine_scaling.sh [STEPS] [N_r list] [OUT_DIR]   (defaults: 500, "0 10 100 300 600", docs)
# Environment: BUILD (build), REPEATS (3), STATES ($BUILD/bench-states), SETTLE (0.02 tau at dt 2e-5:
#   the lattice as built with the lubricant on its hosts; the same short start for every N_r),
#   CALLGRIND=1 adds instructions and L1 data misses per particle-step (valgrind, 20 steps inside
#   Engine::step only; counts, not times: valid on a loaded machine), TIMING=0 skips the timed runs.
# Writes OUT_DIR/performance-scaling.dat (and -instructions.dat) and, with a display or xvfb-run,
# the charts OUT_DIR/performance-scaling.png (and -instructions.png).
set -euo pipefail
cd "$(dirname "$0")/.."
steps=${1:-500}
nrs=${2:-"0 10 100 300 600"}
out=${3:-docs}
build=${BUILD:-build}
repeats=${REPEATS:-3}
settle=${SETTLE:-0.02}
states=${STATES:-$build/bench-states}
bench=$build/bench/bench_engine_steps
mkdir -p "$states" "$out"
data=$out/performance-scaling.dat
idata=$out/performance-instructions.dat
median() { sort -g | awk '{a[NR]=$1} END{print (NR%2)?a[(NR+1)/2]:(a[NR/2]+a[NR/2+1])/2}'; }
timing=${TIMING:-1}
[ "$timing" = 0 ] || echo "# $(date -u +%Y-%m-%dT%H:%MZ) $(uname -n), load $(cut -d' ' -f1-3 /proc/loadavg); $steps steps at dt 1e-5 from a $settle tau settle; median of $repeats" > "$data"
[ "${CALLGRIND:-0}" = 0 ] || echo "# $(date -u +%Y-%m-%dT%H:%MZ) callgrind --cache-sim=yes, 20 steps inside Engine::step, 1 thread; same starts as $data" > "$idata"
printf '%-5s %8s %8s %14s %14s %10s %12s %12s\n' N_r mobile contacts ns/pstep_1t ns/pstep_2t speedup instr/pstep L1miss/pstep
for nr in $nrs; do
  scene=examples/seed_nr$nr.ini
  [ -f "$scene" ] || { scene=$states/seed_nr$nr.ini; sed -E "s/^number_ratio = .*/number_ratio = $nr/" examples/seed_nr100.ini > "$scene"; }
  state=$states/nr$nr-settle$settle-dt2e-5.state
  [ -f "$state" ] || "$bench" settle "$scene" "$state" run.time_step=2e-5 fill.settle_time="$settle" >&2
  declare -A ns=([1]=nan [2]=nan)
  for t in 1 2; do
    [ "$timing" = 0 ] && { "$bench" run "$scene" "$state" 1 1 run.time_step=1e-5 > "$states/last.txt"; break; }
    ns[$t]=$(for r in $(seq "$repeats"); do
      "$bench" run "$scene" "$state" "$steps" "$t" run.time_step=1e-5 | tee "$states/last.txt" |
        sed -E 's/.*particle_steps_per_s=([^ ]+).*/\1/' | awk '{print 1e9/$1}'
    done | median)
  done
  line=$(cat "$states/last.txt")
  mobile=$(sed -E 's/.*mobile=([^ ]+).*/\1/' <<<"$line")
  contacts=$(sed -E 's/.*contacts=([^ ]+).*/\1/' <<<"$line")
  instr=- misses=-
  if [ "${CALLGRIND:-0}" = 1 ]; then
    OMP_WAIT_POLICY=passive valgrind --tool=callgrind --cache-sim=yes --toggle-collect='powderflow::sim::Engine::step()' \
      --callgrind-out-file="$states/cg.out" "$bench" run "$scene" "$state" 20 1 run.time_step=1e-5 > /dev/null 2>&1
    # Columns named by the header line (Ir ... D1mr D1mw ...); totals carry "(100.0%)" after each count.
    read -r instr misses < <(callgrind_annotate "$states/cg.out" | awk -v n="$mobile" '
      /^Ir / {for (k = 1; k <= NF; ++k) col[$k] = k}
      /PROGRAM TOTALS/ {gsub(/\([0-9.]+%\)/, ""); gsub(",", "");
        printf "%.0f %.1f\n", $col["Ir"] / (20 * n), ($col["D1mr"] + $col["D1mw"]) / (20 * n)}')
  fi
  speedup=$(awk -v a="${ns[1]}" -v b="${ns[2]}" 'BEGIN{printf "%.2f", a/b}')
  printf '%-5s %8s %8s %14.1f %14.1f %10s %12s %12s\n' "$nr" "$mobile" "$contacts" "${ns[1]}" "${ns[2]}" "$speedup" "$instr" "$misses"
  if [ "$timing" != 0 ]; then
    echo "1_thread $nr ${ns[1]}" >> "$data"
    echo "2_threads $nr ${ns[2]}" >> "$data"
  fi
  [ "$instr" = - ] || { echo "instructions $nr $instr" >> "$idata"; echo "L1_data_misses $nr $misses" >> "$idata"; }
done
chart=$build/bench/bench_perf_chart
if [ -x "$chart" ]; then
  runner=""
  [ -n "${DISPLAY:-}" ] || runner="xvfb-run -a"
  if [ "$timing" != 0 ]; then
    $runner "$chart" "$out/performance-scaling.png" "powderflow: wall time per mobile particle-step" \
      "N_r (lubricant per bulk particle)" "ns per particle-step" "$data" && echo "wrote $out/performance-scaling.png"
  fi
  if [ "${CALLGRIND:-0}" = 1 ]; then
    $runner "$chart" "$out/performance-instructions.png" "powderflow: instructions per mobile particle-step (callgrind)" \
      "N_r (lubricant per bulk particle)" "instructions per particle-step" "$idata" && echo "wrote $out/performance-instructions.png"
  fi
fi
