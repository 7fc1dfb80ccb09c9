#!/usr/bin/env bash
# The same set-up as the demo, then every test, the sanitizer builds and the fuzzers. CI runs exactly this.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${RILIEVO_BUILD_DIR:-$root/build}

"$root/scripts/deps.sh"
"$root/scripts/bpy_venv.sh" "$build/venv"
# Blender 5.2 as the bpy module runs Python 3.13: its tests need one (pyenv's on these machines).
python313=$("$root/scripts/python313.sh")
bpy52=
if [ -n "$python313" ]; then
  "$root/scripts/bpy_venv.sh" "$build/venv-bpy52" "$python313" "bpy==5.2.*"
  bpy52=$build/venv-bpy52/bin/python
else
  echo "test: no CPython 3.13 here: the cp313 wheel and the bpy 5.2 tests are skipped (ctest lists them as skipped)"
fi
RILIEVO_BUILD_DIR=$build "$root/scripts/build.sh" -DRILIEVO_BUILD_TESTS=ON -DRILIEVO_BPY_PYTHON="$build/venv/bin/python" \
  -DRILIEVO_PACKAGE_DIR="$build/dist" -DRILIEVO_PYTHON313="$python313" -DRILIEVO_BPY52_PYTHON="$bpy52"

# What a user installs: the wheels and the extension (their core's objects come from ccache), for
# the Package.* and Bpy* tests.
RILIEVO_BUILD_DIR=$build "$root/scripts/package.sh" "$build/dist"

(cd "$build" && ctest --output-on-failure -j "${RILIEVO_JOBS:-$(nproc)}" --timeout 900)

# The native suite again under ASan + UBSan with the fuzzers (a fixed seed and run count), then
# the parallel code under ThreadSanitizer.
RILIEVO_SANITIZE_BUILD_DIR=$build/sanitize "$root/scripts/sanitize.sh"
RILIEVO_TSAN_BUILD_DIR=$build/tsan "$root/scripts/tsan.sh"
