#!/usr/bin/env bash
# Installs what Kairos needs (idempotent), builds it in Release with warnings
# as errors, runs every test, then fuzzes the scenario loader and the message
# validators briefly (deploy/fuzz.sh, 20 s each; KAIROS_FUZZ_SECONDS=0 skips).
# Usage: bash deploy/test.sh [BUILD_DIR]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$here/build}"
bash "$here/deploy/setup.sh"
cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=Release -DKAIROS_WERROR=ON
cmake --build "$build" -j"$(nproc)"
ctest --test-dir "$build" --output-on-failure -j"$(nproc)" --timeout 600
if [ "${KAIROS_FUZZ_SECONDS:-20}" != "0" ]; then
  bash "$here/deploy/fuzz.sh" "$build-fuzz" "${KAIROS_FUZZ_SECONDS:-20}"
fi
