#!/usr/bin/env bash
# Builds the libFuzzer targets (clang-14, -fsanitize=fuzzer,address,undefined)
# in their own build directory and runs each for a bounded time.
#   bench/fuzz/run_fuzzers.sh [SECONDS_PER_TARGET] [TARGET ...]
# Environment: FUZZ_BUILD_DIR (default build-fuzz), POWDERFLOW (a built
# powderflow program, to make the H5MD seeds; default build/apps/powderflow).
# Corpora grow in $FUZZ_BUILD_DIR/corpus/<target> across runs; a crashing,
# hanging or leaking input lands in $FUZZ_BUILD_DIR/artifacts/<target>/ — copy
# it to tests/data/fuzz_regressions/<target>/ once fixed. Exit status 1 if
# any target found something.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
seconds=${1:-240}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(scene liggghts_dump h5md_reader)
build=${FUZZ_BUILD_DIR:-$root/build-fuzz}
powderflow=${POWDERFLOW:-$root/build/apps/powderflow}

CC=clang-14 CXX=clang++-14 cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DPOWDERFLOW_FUZZ=ON -DBUILD_TESTING=OFF >"$build.configure.log" 2>&1 ||
  { cat "$build.configure.log"; exit 2; }
cmake --build "$build" -j"$(nproc)" --target "${targets[@]/#/fuzz_}"

seed() {  # seed TARGET: fill the corpus directory once
  local dir=$build/corpus/$1
  [ -n "$(ls -A "$dir" 2>/dev/null)" ] && return 0
  mkdir -p "$dir"
  case $1 in
    scene) cp "$root"/examples/*.ini "$dir"/ ;;
    liggghts_dump) cp "$root"/tests/data/liggghts/dump.tiny "$root"/tests/data/liggghts/dump.tiny.gz "$dir"/ ;;
    h5md_reader)
      [ -x "$powderflow" ] || { echo "need POWDERFLOW=path/to/powderflow for the H5MD seeds" >&2; exit 2; }
      # Small real trajectories: a few frames of 2 bulk + 20 lubricant particles,
      # with and without deflate, float64 and float32, with checkpoints.
      local common=(--quiet --force --set bulk.count=2 --set fill.settle_time=0.01
        --set run.duration=0.02 --set run.output_interval=0.01)
      "$powderflow" run "$root/examples/demo.ini" -o "$dir/deflate.h5" "${common[@]}" >/dev/null
      "$powderflow" run "$root/examples/demo.ini" -o "$dir/plain.h5" "${common[@]}" \
        --set run.compression=0 >/dev/null
      "$powderflow" run "$root/examples/demo.ini" -o "$dir/float32.h5" "${common[@]}" \
        --set run.compression=0 --set run.precision=float32 >/dev/null ;;
  esac
  # fuzz regressions are seeds too: they mark places that broke once
  cp "$root/tests/data/fuzz_regressions/$1"/* "$dir"/ 2>/dev/null || true
}

dictionary() {  # scene keys and section names, so mutations produce valid-looking lines
  local dict=$build/scene.dict
  grep -hoE '^\[[a-z_]+\]|^[a-z_-]+ *=' "$root"/examples/*.ini | sed 's/ *=$/ = /' | sort -u |
    sed 's/"/\\"/g; s/.*/"&"/' >"$dict"
  printf '"inf"\n"nan"\n"1e308"\n"-0"\n"0x10"\n"true"\n"false"\n"\\x0A"\n"#"\n";"\n' >>"$dict"
  echo "$dict"
}

status=0
for t in "${targets[@]}"; do
  seed "$t"
  mkdir -p "$build/artifacts/$t"
  extra=()
  [ "$t" = scene ] && extra=(-dict="$(dictionary)" -max_len=16384)
  # whole trajectories (~1.4 MB, mostly preallocated checkpoint chunks), not a prefix
  [ "$t" = h5md_reader ] && extra=(-max_len=1600000)
  log=$build/fuzz_$t.log
  echo "== fuzz_$t for ${seconds}s (log: $log)"
  (cd "$build" && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    LSAN_OPTIONS=suppressions="$root/tests/lsan.supp" "./bench/fuzz/fuzz_$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -malloc_limit_mb=1024 -print_final_stats=1 -artifact_prefix="$build/artifacts/$t/" \
    "${extra[@]}" "$build/corpus/$t") >"$log" 2>&1 || status=1
  runs=$(grep -oE 'stat::number_of_executed_units: *[0-9]+' "$log" | grep -oE '[0-9]+$' || echo "?")
  echo "   executions: $runs; corpus: $(ls "$build/corpus/$t" | wc -l) files," \
    "$(du -sk "$build/corpus/$t" | cut -f1) KiB; artifacts: $(ls "$build/artifacts/$t" | wc -l)"
  rm -f /dev/shm/powderflow_fuzz_"$t"_* /tmp/powderflow_fuzz_"$t"_*
done
exit $status
