#!/usr/bin/env bash
# The main job: the paper's Section VI scenario at the five initial-error
# scalings s = 0.5, 1, 1.5, 2, 2.5, with summaries and figures.
#   runs/paper-baseline/  the admissible fixed-weight critic (learning off)
#   runs/paper/           the paper as written (learning on, literal update law)
# Usage: bash deploy/run-paper.sh [OUT_DIR]   (installs and builds first if needed)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$here/runs}"
build="$here/build"
bash "$here/deploy/setup.sh"
if [ ! -x "$build/sim/kairos-sim" ]; then
  cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$build" -j"$(nproc)" --target kairos-sim kairos-design
for scenario in paper-baseline paper; do
  echo
  echo "== $scenario =="
  "$build/sim/kairos-sim" --scenario "$here/deploy/scenarios/$scenario.yaml" \
    --sweep 0.5,1,1.5,2,2.5 --out "$out/$scenario"
done
echo
echo "Per run: telemetry.csv, summary.json and figures in $out/<scenario>/scale-<s>/;"
echo "the ||chi(t)|| overlay of all scalings in $out/<scenario>/chi_norm_sweep.png."
