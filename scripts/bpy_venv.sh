#!/usr/bin/env bash
# A virtual environment with Blender 4.5 as the bpy module (PyPI), NumPy and pytest, on
# Debian's Python 3.11 (the Python Blender 3.4 runs too). Reused when already complete.
set -euo pipefail
venv=${1:?usage: bpy_venv.sh VENV_DIR}
if [ -x "$venv/bin/python" ] && "$venv/bin/python" -c "import bpy, numpy" 2>/dev/null; then
  echo "bpy_venv: $venv ready"
  exit 0
fi
/usr/bin/python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check "bpy==4.5.*" numpy pytest
"$venv/bin/python" -c "import bpy; print('bpy_venv: bpy', bpy.app.version_string, 'in', '$venv')"
