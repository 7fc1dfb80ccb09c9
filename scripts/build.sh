#!/usr/bin/env bash
# Configures and builds Rilievo (Release) in build/, reusing it when it is already there.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${RILIEVO_BUILD_DIR:-$root/build}
jobs=${RILIEVO_JOBS:-$(nproc)}
# ccache (scripts/deps.sh installs it) lets the wheels' builds (scripts/package.sh) reuse this
# build's objects of the core: same sources, same flags, so the core is compiled once.
launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi

# Ninja for a new build directory: it compiles a target's sources while the libraries it links are
# still compiling, where make waits for them (a build directory keeps the generator it was made with).
generator=()
[ -f "$build/CMakeCache.txt" ] || generator=(-G Ninja)

cmake "${generator[@]}" -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DPython_EXECUTABLE=/usr/bin/python3 "${launcher[@]}" "$@"
cmake --build "$build" -j "$jobs"
