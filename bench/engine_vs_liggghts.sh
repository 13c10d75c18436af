#!/usr/bin/env bash
# powderflow against LIGGGHTS 3.8 on the seed scene: same settled start, same steps, same dt.
#   bash bench/engine_vs_liggghts.sh [STEPS] [N_r list]      (defaults: 2000, "0 100 300")
# Environment: BUILD (build dir, default build), REPEATS (3), STEPS_<N_r> (steps for that N_r only),
#   RUN_DT (1e-5, the paper's), SETTLE_DT (2e-5), SETTLE_<N_r> (settling time in tau; defaults 5, 2, 1 for 0, 100, 300, else 0.5),
#   STATES (where settled states are kept between runs, default $BUILD/bench-states),
#   START_<N_r> (a trajectory with a checkpoint, e.g. a parked sweep case's carry/checkpoint.h5: start
#   from that flowing state instead of a settled one; powderflow continues it with its contact
#   history, LIGGGHTS starts from its particles without history),
#   SCENE_<N_r> (the scene for that N_r, default examples/seed_nr<N_r>.ini: with START_<N_r> from a
#   sweep case, that case's scene.ini, so both engines run the physics the checkpoint was made with).
# 1. Our engine builds the chute from the scene's seed and settles it inside the side walls at
#    SETTLE_DT (deterministic: the same state on any thread count); the walls are removed and the
#    state saved. 2. The LIGGGHTS deck is written from that state at RUN_DT. 3. REPEATS rounds,
#    interleaved: LIGGGHTS serial, LIGGGHTS on 2 MPI ranks, powderflow on 1 and 2 threads, each
#    STEPS steps from the same state. Prints medians (min-max) of mobile particle-steps per wall
#    second, peak RSS, and the ratio powderflow/LIGGGHTS, best median against best median.
set -euo pipefail
cd "$(dirname "$0")/.."
steps=${1:-2000}
nrs=${2:-"0 100 300"}
build=${BUILD:-build}
repeats=${REPEATS:-3}
run_dt=${RUN_DT:-1e-5}
settle_dt=${SETTLE_DT:-2e-5}
states=${STATES:-$build/bench-states}
bench=$build/bench/bench_engine_steps
mpi="mpirun --allow-run-as-root --oversubscribe -np 2"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$states"

median() { sort -g | awk '{a[NR]=$1} END{m=(NR%2)?a[(NR+1)/2]:(a[NR/2]+a[NR/2+1])/2; printf "%.4g %.3g-%.3g\n", m, a[1], a[NR]}'; }

# One LIGGGHTS run in $1 on launcher $2: prints "rate rss_mb atoms_end".
run_liggghts() {
  local dir=$1 launcher=$2 ranks=1 cmd="liggghts -in in.scene -log none"
  if [ "$launcher" = mpi2 ]; then ranks=2; cmd="$mpi $cmd"; fi
  (cd "$dir" && /usr/bin/time -f '%M' -o time.txt $cmd > out.txt 2>&1) || { echo "liggghts failed: $dir/out.txt" >&2; tail "$dir/out.txt" >&2; exit 1; }
  # "Loop time of T on P procs for N steps with A atoms"; the thermo line before it has the atom count.
  awk -v s="$steps" -v r="$ranks" -v rss="$(tail -1 "$dir/time.txt")" -v mobile="$(cat "$dir/mobile")" '
    $1 ~ /^[0-9]+$/ && NF == 3 {atoms = $2}
    /Loop time of/ {t = $4}
    END {printf "%.4g %.1f %d\n", mobile * s / t, rss / 1024 * r, atoms}' "$dir/out.txt"
}

printf '# %s, %s (%s), %d cores, load %s\n' "$(date -u +%Y-%m-%dT%H:%MZ)" "$(uname -n)" \
  "$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)" "$(nproc)" "$(cut -d' ' -f1-3 /proc/loadavg)"
printf '# dt=%s from a state settled at dt=%s; %d interleaved repeats, median (min-max)\n' \
  "$run_dt" "$settle_dt" "$repeats"
printf '%-5s %6s %-20s %8s %8s %26s %9s\n' "N_r" "steps" "engine" "mobile" "contacts" "particle-steps/s" "peak_MB"
all_steps=$steps
for nr in $nrs; do
  var=STEPS_$nr
  steps=${!var:-$all_steps}
  var=SCENE_$nr
  scene=${!var:-examples/seed_nr$nr.ini}
  default_settle=0.5
  case $nr in 0) default_settle=5 ;; 100) default_settle=2 ;; 300) default_settle=1 ;; esac
  var=SETTLE_$nr
  settle=${!var:-$default_settle}
  state=$states/nr$nr-settle$settle-dt$settle_dt.state
  var=START_$nr
  if [ -n "${!var:-}" ]; then
    state=${!var}
    [ -f "$state" ] || { echo "engine_vs_liggghts.sh: $var=$state: no such file" >&2; exit 2; }
    echo "# N_r = $nr starts from the checkpoint of $state, scene $scene" >&2
  elif [ ! -f "$state" ]; then
    "$bench" settle "$scene" "$state" run.time_step="$settle_dt" fill.settle_time="$settle" >&2
  fi
  dir=$work/nr$nr
  mkdir -p "$dir"
  "$bench" deck "$scene" "$state" "$dir/in.scene" "$steps" "$steps" run.time_step="$run_dt"
  awk '/^Atoms/{a=1;next} /^Velocities/{a=0} a&&NF>=7&&$2!=3{n++} END{print n}' "$dir/data.scene" > "$dir/mobile"
  total=$(awk '/^Atoms/{a=1;next} /^Velocities/{a=0} a&&NF>=7{n++} END{print n}' "$dir/data.scene")
  : > "$dir/results"
  for rep in $(seq "$repeats"); do
    for launcher in serial mpi2; do
      result=$(run_liggghts "$dir" "$launcher")
      read -r rate rss atoms <<<"$result"
      [ "$atoms" = "$total" ] || echo "warning: LIGGGHTS $launcher ended with $atoms of $total atoms (lost)" >&2
      echo "liggghts-$launcher $rate $rss" >> "$dir/results"
    done
    for t in 1 2; do
      line=$("$bench" run "$scene" "$state" "$steps" "$t" run.time_step="$run_dt")
      rate=$(sed -E 's/.*particle_steps_per_s=([^ ]+).*/\1/' <<<"$line")
      rss=$(sed -E 's/.*peak_rss_mb=([^ ]+).*/\1/' <<<"$line")
      sed -E 's/.*contacts=([^ ]+).*/\1/' <<<"$line" > "$dir/contacts"
      echo "powderflow-${t}thread $rate $rss" >> "$dir/results"
    done
  done
  best_lg=0 best_pf=0 rss_lg=0 rss_pf=0
  for engine in liggghts-serial liggghts-mpi2 powderflow-1thread powderflow-2thread; do
    read -r med range < <(awk -v e="$engine" '$1==e{print $2}' "$dir/results" | median)
    rss=$(awk -v e="$engine" '$1==e && $3>m{m=$3} END{print m}' "$dir/results")
    printf '%-5s %6s %-20s %8s %8s %10s (%13s) %9s\n' "$nr" "$steps" "$engine" "$(cat "$dir/mobile")" \
      "$(cat "$dir/contacts")" "$med" "$range" "$rss"
    if [[ $engine == liggghts* ]]; then
      if awk -v a="$med" -v b="$best_lg" 'BEGIN{exit !(a>b)}'; then best_lg=$med; rss_lg=$rss; fi
    elif awk -v a="$med" -v b="$best_pf" 'BEGIN{exit !(a>b)}'; then best_pf=$med; rss_pf=$rss; fi
  done
  printf '%-5s %6s %-20s %s\n' "$nr" "$steps" "ratio best/best" \
    "$(awk -v a="$best_pf" -v b="$best_lg" -v m="$rss_pf" -v n="$rss_lg" \
      'BEGIN{printf "speed %.2f, peak memory %.2f", a/b, m/n}')"
done
