#!/usr/bin/env bash
# Set up, build and run the default demo (README command 1): a tiny chute scene
# is simulated, its trajectory analysed, and an x–z snapshot rendered, in ./out/demo.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh >/dev/null
out=out/demo
mkdir -p "$out"
pf=build/apps/powderflow
"$pf" run examples/demo.ini -o "$out/run.h5" --force --quiet
"$pf" info "$out/run.h5"
"$pf" analyze "$out/run.h5" --out "$out/analysis" --all --plots --force
"$pf" render "$out/run.h5" --frame -1 -o "$out/snapshot.png" --force
echo "demo: wrote $out/run.h5 (trajectory), $out/analysis/ (CSV + summary.json), $out/snapshot.png"
