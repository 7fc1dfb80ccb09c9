#!/usr/bin/env bash
# Configures and builds Rilievo (Release) in build/, reusing it when it is already there.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${RILIEVO_BUILD_DIR:-$root/build}
jobs=${RILIEVO_JOBS:-$(nproc)}

cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DPython_EXECUTABLE=/usr/bin/python3 "$@"
cmake --build "$build" -j "$jobs"
