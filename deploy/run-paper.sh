#!/usr/bin/env bash
# The main job: the paper's Section VI scenario, distributed (one process per
# follower, plus the plant, the leader and the attacker, talking only over
# Fast DDS), at the five initial-error scalings s = 0.5, 1, 1.5, 2, 2.5, with
# summaries and figures:
#   runs/paper-learned/   certified off-policy learning from the admissible critic
#   runs/paper-baseline/  the admissible fixed-weight critic (learning off)
#   runs/paper/           the paper as written (learning on, literal update law)
#   runs/paper-learned-secure/  the learned run at s = 1 on a secure bus
#                         (DDS-Security), checked equal to the insecure one
#   runs/learning/        fixed / control / learned: J after the hand-over (in process)
#   runs/episodes/        five episodes at s = 1, from the second on with the planned transient
# Each run is lockstep, so its telemetry equals kairos-sim's value for value.
# Usage: bash deploy/run-paper.sh [OUT_DIR] [extra kairos-launch options, e.g. --mode realtime]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$here/runs}"
shift || true
build="$here/build"
bash "$here/deploy/setup.sh"
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$build" -j"$(nproc)" --target kairos-launch kairos-plant kairos-leader kairos-agent kairos-attacker kairos-sim kairos-echo
for scenario in paper-learned paper-baseline paper; do
  echo
  echo "== $scenario: 5 distributed runs =="
  "$build/bin/kairos-launch" --scenario "$here/deploy/scenarios/$scenario.yaml" \
    --sweep 0.5,1,1.5,2,2.5 --out "$out/$scenario" "$@"
done
echo
echo "== paper-learned at s = 1 on a secure bus (DDS-Security: identities, permissions, encryption) =="
"$build/bin/kairos-launch" --scenario "$here/deploy/scenarios/paper-learned.yaml" --scale 1 \
  --out "$out/paper-learned-secure" --secure "$@"
if [ $# -eq 0 ]; then
  if cmp -s "$out/paper-learned/scale-1/telemetry.csv" "$out/paper-learned-secure/telemetry.csv"; then
    echo "secure run: telemetry identical to the insecure run at s = 1, value for value"
  else
    echo "secure run: telemetry DIFFERS from the insecure run at s = 1" >&2
    exit 1
  fi
fi
py="${KAIROS_PYTHON:-/usr/bin/python3}"
[ -x "$py" ] || py=python3
echo
echo "== did learning help? fixed critic / control (learning.hand_over=false) / learned, in process (equal to lockstep) =="
"$py" "$here/deploy/learning-table.py" --bin "$build/bin" --out "$out/learning"
echo
echo "== episode to episode at s = 1: the planned transient, kept where the measured cost confirms it =="
"$py" "$here/deploy/episodes.py" --scenario "$here/deploy/scenarios/paper-learned.yaml" --episodes 5 --scale 1 \
  --bin "$build/bin" --out "$out/episodes"
echo
echo "Per run: telemetry.csv, summary.json, logs/ (one per process) and figures in $out/<scenario>/scale-<s>/;"
echo "the ||chi(t)|| overlay of all scalings in $out/<scenario>/chi_norm_sweep.png."
