#!/usr/bin/env bash
# ThreadSanitizer over the parallel code, in a build directory of its own: clang with Debian's
# libomp, whose Archer tool tells ThreadSanitizer about OpenMP's barriers (gcc's ThreadSanitizer
# does not see libgomp's). Runs the native tests whose code runs on several threads, then a relief
# solved from a Python worker thread with the GIL released (Debian's Python, its main built with
# ThreadSanitizer's runtime: tests/tsan/python_main.cpp). Any report fails the script.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${RILIEVO_TSAN_BUILD_DIR:-$root/build/tsan}
jobs=${RILIEVO_JOBS:-$(nproc)}

generator=()
[ -f "$build/CMakeCache.txt" ] || generator=(-G Ninja)  # as scripts/build.sh
CC=clang CXX=clang++ cmake "${generator[@]}" -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Tsan -DCMAKE_CXX_FLAGS_TSAN="-O1 -gline-tables-only" \
  -DRILIEVO_SANITIZE=thread -DRILIEVO_BUILD_TESTS=ON -DRILIEVO_BUILD_PYTHON=ON -DPython_EXECUTABLE=/usr/bin/python3 > "$build.configure.log" \
  || { cat "$build.configure.log" >&2; exit 1; }
cmake --build "$build" -j "$jobs" --target rilievo_tests _rilievo rilievo_tsan_python

archer=$(find /usr/lib/llvm-*/lib -name libarcher.so 2>/dev/null | head -n 1)
[ -n "$archer" ] || { echo "tsan: libarcher.so not found: apt-get install libomp-14-dev" >&2; exit 1; }
export OMP_TOOL_LIBRARIES=$archer
# OpenBLAS is not built with ThreadSanitizer and hands work to its own threads through atomics it
# cannot see: one thread keeps every BLAS call on the thread that makes it, where it is seen.
export OPENBLAS_NUM_THREADS=1
export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 exitcode=66 suppressions=$root/tests/tsan/suppressions.txt"
# Without address-space randomization ThreadSanitizer's shadow memory always fits (kernels with
# more random bits than it expects break it otherwise).
no_aslr=()
setarch "$(uname -m)" -R true 2>/dev/null && no_aslr=(setarch "$(uname -m)" -R)

# The tests whose code runs on more than one thread: the parallel stages against one thread and
# two reliefs at once (Threads), the sparse forward solves side by side (StageCholmod), the kept
# factorizations and Schur updates (StageSolver), the analysis beside the stages and the stage
# callbacks (Progress, Pipeline re-solves), the kept solid's tiles simplified on every core and
# stopped from one of them (LeanSurface).
subset='Threads.*:StageCholmod.*:StageSolver.*:Progress.*:Pipeline.ResolveBetaReusesTheFactorization:Pipeline.AFewEditedHandlesUpdateAKeptFactorization'
subset+=':LeanSurface.TheVoxelsSurfaceComesBackClosedEmbeddedLeanAndWithinTheTolerance:LeanSurface.ItStopsWhenItsStepSaysSo'
echo "tsan: native tests $subset"
# (the build has only the files that hold these tests, tests/CMakeLists.txt: each must be found)
for pattern in ${subset//:/ }; do
  "$build/tests/rilievo_tests" --gtest_list_tests --gtest_filter="$pattern" | grep -q '^  ' ||
    { echo "tsan: no test $pattern in the build: tests/CMakeLists.txt's list of files for ThreadSanitizer misses it" >&2; exit 1; }
done
"${no_aslr[@]}" "$build/tests/rilievo_tests" --gtest_filter="$subset" --gtest_brief=1

module=$(dirname "$(find "$build/native" -name '_rilievo*.so' | head -n 1)")
echo "tsan: tests/tsan/python_worker.py, the module from $module in Debian's Python"
RILIEVO_MODULE_DIR=$module "${no_aslr[@]}" "$build/tests/rilievo_tsan_python" "$root/tests/tsan/python_worker.py"
echo "tsan: clean (no report)"
