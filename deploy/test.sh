#!/usr/bin/env bash
# Installs what Kairos needs (idempotent), builds it in Release with warnings
# as errors, runs every test, then fuzzes the scenario loader and the message
# validators briefly (deploy/fuzz.sh, 20 s each; KAIROS_FUZZ_SECONDS=0 skips).
# Usage: bash deploy/test.sh [BUILD_DIR]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$here/build}"
phase_start=$(date +%s)
phase() { echo "test: $1 took $(( $(date +%s) - phase_start )) s"; phase_start=$(date +%s); }
bash "$here/deploy/setup.sh"
phase "setup"
# it.containers needs podman and the Debian base images (debootstrap, ~3 min on
# a fresh machine, mostly download): made beside the compile, not after it.
mkdir -p "$build"
base_pid=""
if [ "$(id -u)" -eq 0 ] && [ "${KAIROS_CONTAINERS:-1}" != "0" ]; then
  bash "$here/deploy/containers.sh" base >"$build/containers-base.log" 2>&1 &
  base_pid=$!
fi
cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=Release -DKAIROS_WERROR=ON
cmake --build "$build" -j"$(nproc)"
if [ -n "$base_pid" ] && ! wait "$base_pid"; then
  echo "test: deploy/containers.sh base failed (it.containers will fail too):" >&2
  tail -20 "$build/containers-base.log" >&2
fi
phase "the build (and the container base images beside it)"
ctest --test-dir "$build" --output-on-failure -j"$(nproc)" --timeout 600
phase "the tests"
if [ "${KAIROS_FUZZ_SECONDS:-20}" != "0" ]; then
  bash "$here/deploy/fuzz.sh" "$build-fuzz" "${KAIROS_FUZZ_SECONDS:-20}"
  phase "fuzzing (its build included)"
fi
