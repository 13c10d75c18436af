#!/usr/bin/env bash
# Set up, build and run every test (README command 2; CI runs exactly this).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
(cd build && ctest --output-on-failure -j"$(nproc)")

# Stage 2: unit and verification tests under AddressSanitizer + UBSan
# (docs/reliability.md). Leaks are errors; tests/lsan.supp lists the
# third-party libraries whose leaks are suppressed, never our code.
# Left out here (they pass in stage 1): the x-z rendering tests, whose only
# reports are VTK/Mesa allocations left at exit (frames without symbols, so a
# suppression cannot name them), and the peak-RSS bound of the memory
# estimate, which ASan's shadow memory inflates ~5x.
asan_exclude='^XzRenderer\.|^Render\.|^MemoryLimit\.EstimateBoundsTheMeasuredPeakRss$'
# -O1 (ASan's advice): compiling dominates this stage, and -O1 compiles the
# engine's SIMD pair passes ~25 % faster than -O2.
cmake -S . -B build-asan -DPOWDERFLOW_SANITIZE=ON -DPOWDERFLOW_BUILD_BENCH=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g -DNDEBUG" >/dev/null
cmake --build build-asan -j"$(nproc)" --target unit_and_verification_tests
# The suppressions path in quotes: the sanitizers split their options at spaces (a checkout may hold one).
(cd build-asan &&
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
  LSAN_OPTIONS="suppressions=\"$PWD/../tests/lsan.supp\"" \
  ctest --output-on-failure -j"$(nproc)" -L 'unit|verification' -E "$asan_exclude")
