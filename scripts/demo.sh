#!/usr/bin/env bash
# One command from a fresh Debian 12 machine to a relief: installs what is missing, builds,
# generates a sample model, and turns it into a relief with its report.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${RILIEVO_BUILD_DIR:-$root/build}
out=${RILIEVO_DEMO_DIR:-$root/out/demo}

"$root/scripts/deps.sh"
RILIEVO_BUILD_DIR=$build "$root/scripts/build.sh" -DRILIEVO_BUILD_TESTS=OFF

mkdir -p "$out"
"$build/rilievo_shapes" skeleton "$out/skeleton.obj" --subdivisions 3
"$build/rilievo" "$out/skeleton.obj" "$out/skeleton_relief.obj" --report "$out/skeleton_report.json" \
  --preview "$out/skeleton"

echo
echo "demo: model   $out/skeleton.obj"
echo "demo: relief  $out/skeleton_relief.obj"
echo "demo: report  $out/skeleton_report.json"
echo "demo: images  $out/skeleton_front.png $out/skeleton_side.png $out/skeleton_angle.png"
