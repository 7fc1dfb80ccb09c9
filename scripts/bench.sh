#!/usr/bin/env bash
# The benchmark: every stage's time and peak memory on generated blobs of 20k, 100k, 500k and
# 1M vertices, a multi-part figure, and the larger, the many-part and the hard-surface meshes of
# ../shared/meshes when present, against a bare CHOLMOD factor + solve of the same system. Not a
# test: minutes, not seconds.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${RILIEVO_BUILD_DIR:-$root/build}
"$root/scripts/deps.sh"
RILIEVO_BUILD_DIR=$build "$root/scripts/build.sh"
shared=$root/../shared/meshes
"$build/rilievo_bench" --out "$build/bench.md" ${shared:+--shared "$shared" --views "$root/tests/data/shared_views.json"} "$@"
echo "bench: table in $build/bench.md, log-log plot in $build/bench.png"
