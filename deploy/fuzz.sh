#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for
# SECONDS (default 20) from a seed corpus: the shipped scenarios and the
# hostile corpus for the loader, nothing for the messages (libFuzzer finds
# the CDR layout itself). A crash leaves its input in BUILD_DIR/crashes/.
# Usage: bash deploy/fuzz.sh [BUILD_DIR] [SECONDS]     (longer by hand: 600)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$(realpath -m "${1:-$here/build-fuzz}")"
seconds="${2:-20}"
cmake -S "$here" -B "$build" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" -DKAIROS_FUZZ=ON \
  -DKAIROS_BUILD_TESTS=OFF -DKAIROS_BUILD_BENCH=OFF -DKAIROS_WERROR=ON > "$build.configure.log"
cmake --build "$build" -j"$(nproc)" --target kairos_fuzzers
mkdir -p "$build/corpus/scenario" "$build/corpus/messages" "$build/crashes"
cp "$here"/deploy/scenarios/*.yaml "$here"/tests/hostile/*.yaml "$build/corpus/scenario/"
for t in scenario messages; do
  echo "fuzz: kairos_fuzz_$t for $seconds s"
  (cd "$build/crashes" && "$build/bin/kairos_fuzz_$t" -max_total_time="$seconds" -max_len=65536 -timeout=10 \
     -rss_limit_mb=2048 -print_final_stats=1 "$build/corpus/$t" 2>&1 | tail -n 12)
done
echo "fuzz: no crash"
