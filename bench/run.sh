#!/usr/bin/env bash
# One command for the benchmark suite: installs, builds in Release (build-bench/)
# and runs bench/run.py. Usage: bash bench/run.sh [--quick] [--long] [--out DIR]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$here/build-bench"
out="$build/results"
args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    *) args+=("$1"); shift ;;
  esac
done
bash "$here/deploy/setup.sh"
cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=Release -DKAIROS_BUILD_TESTS=OFF > /dev/null
cmake --build "$build" -j"$(nproc)"
/usr/bin/python3 "$here/bench/run.py" --bin "$build/bin" --out "$out" "${args[@]}"
