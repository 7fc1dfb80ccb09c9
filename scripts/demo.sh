#!/usr/bin/env bash
# One command from a fresh Debian 12 machine to a relief: installs what is missing, builds,
# generates a sample model, and turns it into a relief with its report.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${RILIEVO_BUILD_DIR:-$root/build}
out=${RILIEVO_DEMO_DIR:-$root/out/demo}

"$root/scripts/deps.sh"
RILIEVO_BUILD_DIR=$build "$root/scripts/build.sh"

mkdir -p "$out"
"$build/rilievo_shapes" skeleton "$out/skeleton.obj" --subdivisions 3
"$build/rilievo" "$out/skeleton.obj" "$out/skeleton_relief.obj" --report "$out/skeleton_report.json" \
  --preview "$out/skeleton"

echo
echo "demo: model   $out/skeleton.obj"
echo "demo: relief  $out/skeleton_relief.obj"
echo "demo: report  $out/skeleton_report.json"
echo "demo: images  $out/skeleton_front.png $out/skeleton_side.png $out/skeleton_angle.png"

# Blender: the add-on on a sample scene, rendered beside its source (a clean user folder, so
# the user's own Blender set-up is left alone).
user=$(mktemp -d)
trap 'rm -rf "$user"' EXIT
BLENDER_USER_SCRIPTS=$user/scripts BLENDER_USER_CONFIG=$user/config \
  env -u PYENV_VERSION PATH=/usr/local/bin:/usr/bin:/bin \
  blender -b --factory-startup "$root/blend_samples/suzanne.blend" --python-exit-code 1 \
  --python "$root/scripts/blender_demo.py" -- --zip "$build/rilievo_addon.zip" --out "$out" 2>&1 | grep '^demo:'

