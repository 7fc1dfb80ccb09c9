#!/usr/bin/env bash
# The native test suite under AddressSanitizer and UndefinedBehaviorSanitizer (clang, a build
# directory of its own), then each libFuzzer target: the committed corpus replayed, then a fixed
# number of runs from a fixed seed. Any sanitizer report, failed test or fuzzer find fails it.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${RILIEVO_SANITIZE_BUILD_DIR:-$root/build/sanitize}
jobs=${RILIEVO_JOBS:-$(nproc)}

# -O1 with line tables: enough for the sanitizers' reports, and quicker to build than -O2 -g.
generator=()
[ -f "$build/CMakeCache.txt" ] || generator=(-G Ninja)  # as scripts/build.sh
CC=clang CXX=clang++ cmake "${generator[@]}" -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Sanitize -DCMAKE_CXX_FLAGS_SANITIZE="-O1 -gline-tables-only" \
  -DRILIEVO_SANITIZE=address,undefined -DRILIEVO_BUILD_FUZZERS=ON -DRILIEVO_BUILD_PYTHON=OFF -DRILIEVO_BUILD_TESTS=ON
cmake --build "$build" -j "$jobs"

export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS=suppressions=$root/tests/native/lsan_suppressions.txt
# libomp's idle threads spin after each parallel loop by default, on the cores the sanitized
# work itself needs; passive threads sleep instead.
export OMP_WAIT_POLICY=passive
# Left to the Release suite, being minutes at the sanitizers' pace through code the other tests
# here and the fuzzers already take: the tests on ../shared/meshes (Meshes/*, Shared*); the thread
# tests, whose parallel stages every run here takes too (ThreadSanitizer has them, scripts/tsan.sh);
# and PrusaSlicer slicing the CLI's solids (the CLI writes its solids in SolidBudget too).
(cd "$build" && ctest --output-on-failure -j "$jobs" --timeout 900 \
  -E '^(Meshes/|Shared|Threads\.|Solids\.CommandLineWrites3MFAndSTLThatPrusaSlicerSlices$)')

# The verdict must not depend on the machine: no wall-clock budget, only a seed and a run count
# (the same binary and corpus fuzz the same inputs everywhere), and memory limits that make a
# blow-up a find (-malloc_limit_mb: no single allocation above it; -rss_limit_mb: the process).
declare -A runs=([fuzz_mesh_readers]=${RILIEVO_FUZZ_READER_RUNS:-300000} [fuzz_pipeline]=${RILIEVO_FUZZ_PIPELINE_RUNS:-1000})
artifacts=$build/fuzz-artifacts
rm -rf "$artifacts"
mkdir -p "$artifacts"
limits=(-rss_limit_mb=2048 -malloc_limit_mb=256 -timeout=20)

report_finds() {
  local target=$1
  echo "sanitize: $target found inputs that crash, hang or exhaust memory; each joins tests/fuzz/corpus/${target#fuzz_}/ as a found_* seed once fixed:" >&2
  for found in "$artifacts/$target"-*; do
    [ -e "$found" ] || continue
    echo "  $found (base64): $(base64 -w0 "$found")" >&2
  done
  exit 1
}

for target in fuzz_mesh_readers fuzz_pipeline; do
  fuzzer=$build/tests/fuzz/$target
  seeds=("$root/tests/fuzz/corpus/${target#fuzz_}"/*)
  echo "sanitize: $target replays its ${#seeds[@]} corpus inputs"
  "$fuzzer" "${limits[@]}" -artifact_prefix="$artifacts/$target-" "${seeds[@]}" > "$artifacts/$target-replay.log" 2>&1 ||
    { tail -n 30 "$artifacts/$target-replay.log" >&2; report_finds "$target"; }
  corpus=$(mktemp -d)
  cp "${seeds[@]}" "$corpus/"
  echo "sanitize: $target, ${runs[$target]} runs from seed 1"
  "$fuzzer" -seed=1 -runs="${runs[$target]}" -reload=0 "${limits[@]}" -print_final_stats=1 \
    -artifact_prefix="$artifacts/$target-" "$corpus" > "$artifacts/$target.log" 2>&1 ||
    { tail -n 30 "$artifacts/$target.log" >&2; rm -rf "$corpus"; report_finds "$target"; }
  grep -E '^(Done|stat::(number_of_executed_units|new_units_added|peak_rss_mb))' "$artifacts/$target.log"
  rm -rf "$corpus"
done
echo "sanitize: clean"
