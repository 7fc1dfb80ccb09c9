#!/usr/bin/env bash
# The same set-up as the demo, then every test, the sanitizer builds and the fuzzers. CI runs exactly this.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${RILIEVO_BUILD_DIR:-$root/build}

"$root/scripts/deps.sh"
"$root/scripts/bpy_venv.sh" "$build/venv"
RILIEVO_BUILD_DIR=$build "$root/scripts/build.sh" -DRILIEVO_BUILD_TESTS=ON -DRILIEVO_BPY_PYTHON="$build/venv/bin/python"

(cd "$build" && ctest --output-on-failure -j "${RILIEVO_JOBS:-$(nproc)}" --timeout 900)

# The native suite again under ASan + UBSan with the fuzzers (a fixed seed and run count), then
# the parallel code under ThreadSanitizer.
RILIEVO_SANITIZE_BUILD_DIR=$build/sanitize "$root/scripts/sanitize.sh"
RILIEVO_TSAN_BUILD_DIR=$build/tsan "$root/scripts/tsan.sh"
