#!/usr/bin/env bash
# Physics agreement of the two engines from the same settled start (see bench/flow_agreement.cpp):
#   bash bench/flow_agreement.sh N_r STEPS EVERY
# Uses the state bench/engine_vs_liggghts.sh settled (same BUILD, STATES, SETTLE_DT, SETTLE_<N_r>
# defaults), runs LIGGGHTS serial for STEPS steps at RUN_DT with a dump every EVERY steps, then
# powderflow for the same steps, and compares mean bulk v_x and the flowing layer's packing fraction.
set -euo pipefail
cd "$(dirname "$0")/.."
nr=$1 steps=$2 every=$3
build=${BUILD:-build}
run_dt=${RUN_DT:-1e-5}
settle_dt=${SETTLE_DT:-2e-5}
states=${STATES:-$build/bench-states}
default_settle=0.5
case $nr in 0) default_settle=5 ;; 100) default_settle=2 ;; 300) default_settle=1 ;; esac
var=SETTLE_$nr
settle=${!var:-$default_settle}
scene=examples/seed_nr$nr.ini
state=$states/nr$nr-settle$settle-dt$settle_dt.state
mkdir -p "$states"
if [ ! -f "$state" ]; then
  "$build/bench/bench_engine_steps" settle "$scene" "$state" run.time_step="$settle_dt" fill.settle_time="$settle" >&2
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$build/bench/bench_engine_steps" deck "$scene" "$state" "$work/in.scene" "$steps" "$every" run.time_step="$run_dt"
(cd "$work" && liggghts -in in.scene -log none > out.txt 2>&1) || { tail "$work/out.txt" >&2; exit 1; }
echo "# N_r=$nr, start settled $settle tau at dt=$settle_dt, flow at dt=$run_dt"
"$build/bench/bench_flow_agreement" "$scene" "$state" "$work/dump.scene" "$steps" "$every" run.time_step="$run_dt"
