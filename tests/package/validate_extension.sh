#!/usr/bin/env bash
# Blender's own validator (bl_pkg/cli/blender_ext.py from the bpy module of PYTHON's venv) on the
# extension zip.   validate_extension.sh PYTHON ZIP
set -euo pipefail
python=$1 zip=$2
[ -f "$zip" ] || { echo "validate_extension: no $zip: scripts/package.sh makes it" >&2; exit 1; }
site=$("$python" -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")
tool=$(find "$site/bpy" -path '*/addons_core/bl_pkg/cli/blender_ext.py' | head -1)
[ -n "$tool" ] || { echo "validate_extension: no blender_ext.py in $site/bpy" >&2; exit 1; }
echo "validate_extension: $tool"
"$python" "$tool" validate "$zip"
