#!/usr/bin/env bash
# The native test suite under AddressSanitizer and UndefinedBehaviorSanitizer (clang, a build
# directory of its own), then each libFuzzer target for a bounded time on a copy of the corpus.
# Any sanitizer report, failed test or fuzzer crash fails the script.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${RILIEVO_SANITIZE_BUILD_DIR:-$root/build/sanitize}
seconds=${RILIEVO_FUZZ_SECONDS:-60}
runs=${RILIEVO_FUZZ_RUNS:-300000}
jobs=${RILIEVO_JOBS:-$(nproc)}

# -O1 with line tables: enough for the sanitizers' reports, and quicker to build than -O2 -g.
CC=clang CXX=clang++ cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Sanitize -DCMAKE_CXX_FLAGS_SANITIZE="-O1 -gline-tables-only" \
  -DRILIEVO_SANITIZE=address,undefined -DRILIEVO_BUILD_FUZZERS=ON -DRILIEVO_BUILD_PYTHON=OFF -DRILIEVO_BUILD_TESTS=ON
cmake --build "$build" -j "$jobs"

export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
(cd "$build" && ctest --output-on-failure -j "$jobs" --timeout 900)

for target in fuzz_mesh_readers fuzz_pipeline; do
  corpus=$(mktemp -d)
  cp "$root/tests/fuzz/corpus/${target#fuzz_}"/* "$corpus/" 2>/dev/null || true
  echo "sanitize: $target, ${runs} runs (at most ${seconds} s)"
  # A fixed seed and run count: the same binary and corpus fuzz the same inputs on every machine,
  # so CI is not red by chance; the time bound caps a slow machine.
  "$build/tests/fuzz/$target" -seed=1 -runs="$runs" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=4096 \
    -print_final_stats=1 \
    -artifact_prefix="$build/$target-" "$corpus" 2>&1 | tail -n 12
  rm -rf "$corpus"
done
echo "sanitize: clean"
