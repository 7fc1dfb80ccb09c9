#!/usr/bin/env bash
# A virtual environment with Blender as the bpy module (PyPI), NumPy, pytest, and the
# robust-laplacian package with SciPy (the intrinsic Laplacian's oracle). Reused when already
# complete.
#   bpy_venv.sh VENV_DIR                       Blender 4.5 on Debian's Python 3.11 (the Python
#                                              Blender 3.4 runs too)
#   bpy_venv.sh VENV_DIR PYTHON 'bpy==5.2.*'   another Blender on the Python its bpy is made for
set -euo pipefail
venv=${1:?usage: bpy_venv.sh VENV_DIR [PYTHON BPY_REQUIREMENT]}
python=${2:-/usr/bin/python3}
requirement=${3:-bpy==4.5.*}
if [ -x "$venv/bin/python" ] && "$venv/bin/python" -c "import bpy, numpy, robust_laplacian, scipy" 2>/dev/null; then
  echo "bpy_venv: $venv ready"
  exit 0
fi
"$python" -m venv "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check "$requirement" numpy pytest robust-laplacian scipy
"$venv/bin/python" -c "import bpy; print('bpy_venv: bpy', bpy.app.version_string, 'in', '$venv')"
