#!/usr/bin/env bash
# powderflow against LIGGGHTS 3.8 on the seed scene, same start, same steps.
#   bash bench/engine_vs_liggghts.sh [STEPS] [N_r list]     (defaults: 2000, "0 100 300")
# For each N_r: our settled initial state is exported as a LIGGGHTS deck; LIGGGHTS runs it
# serial and on 2 MPI ranks; powderflow runs the same state on 1 and 2 threads. Prints
# particle-steps/s (mobile particles), peak memory, and the ratio powderflow/LIGGGHTS, best against best.
# Settling is shortened (fill.settle_time, SETTLE below) so the bench is minutes long; both
# engines start from the same settled state, so the comparison is fair.
set -euo pipefail
cd "$(dirname "$0")/.."
steps=${1:-2000}
nrs=${2:-"0 100 300"}
settle=${SETTLE:-0.05}
build=${BUILD:-build}
pf=$build/apps/powderflow
bench=$build/bench/bench_engine_steps
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mpi="mpirun --allow-run-as-root --oversubscribe -np 2"

printf '# %s, %s, %d cores, steps=%d, dt from the scene (paper: 1e-5), settle=%s tau\n' \
  "$(date -u +%Y-%m-%dT%H:%MZ)" "$(uname -n)" "$(nproc)" "$steps" "$settle"
printf '%-5s %-22s %12s %14s %10s\n' "N_r" "engine" "mobile" "particle-st/s" "peak_MB"
for nr in $nrs; do
  scene=examples/seed_nr$nr.ini
  dir=$work/nr$nr
  mkdir -p "$dir"
  "$pf" export-liggghts "$scene" -o "$dir/in.scene" --set fill.settle_time="$settle" \
    --steps "$steps" --dump-every "$steps" --force >/dev/null 2>&1
  best_lg=0
  for launcher in serial mpi2; do
    cmd="liggghts -in in.scene -log none"
    [ "$launcher" = mpi2 ] && cmd="$mpi $cmd"
    (cd "$dir" && /usr/bin/time -f '%M' -o time.txt $cmd > out.txt 2>&1)
    # "Loop time of T on P procs for N steps with A atoms"
    loop=$(grep -m1 'Loop time of' "$dir/out.txt" | awk '{print $4}')
    mem=$(grep -m1 'Memory usage per processor' "$dir/out.txt" | awk '{print $6}')
    ranks=$([ "$launcher" = mpi2 ] && echo 2 || echo 1)
    mobile=$(awk '/^Atoms/{a=1;next} /^Velocities/{a=0} a&&NF>=7&&$2!=3{n++} END{print n}' "$dir/data.scene")
    rate=$(awk -v n="$mobile" -v s="$steps" -v t="$loop" 'BEGIN{printf "%.4g", n*s/t}')
    rss=$(awk -v k="$(cat "$dir/time.txt")" -v r="$ranks" 'BEGIN{printf "%.1f", k/1024*r}')
    printf '%-5s %-22s %12s %14s %10s\n' "$nr" "liggghts-$launcher" "$mobile" "$rate" "$rss"
    best_lg=$(awk -v a="$best_lg" -v b="$rate" 'BEGIN{print (b>a)?b:a}')
    best_lg_rss=${best_lg_rss:-$rss}
  done
  best_pf=0
  for t in 1 2; do
    line=$("$bench" "$scene" "$steps" "$t" fill.settle_time="$settle")
    rate=$(sed -E 's/.*particle_steps_per_s=([^ ]+).*/\1/' <<<"$line")
    rss=$(sed -E 's/.*peak_rss_mb=([^ ]+).*/\1/' <<<"$line")
    mobile=$(sed -E 's/.*mobile=([^ ]+).*/\1/' <<<"$line")
    printf '%-5s %-22s %12s %14s %10s\n' "$nr" "powderflow-${t}thread" "$mobile" "$rate" "$rss"
    best_pf=$(awk -v a="$best_pf" -v b="$rate" 'BEGIN{print (b>a)?b:a}')
  done
  printf '%-5s %-22s %27s\n' "$nr" "ratio best/best" "$(awk -v a="$best_pf" -v b="$best_lg" 'BEGIN{printf "%.2f", a/b}')"
  unset best_lg_rss
done
