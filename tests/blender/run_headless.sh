#!/usr/bin/env bash
# Runs a Blender test script headless with a clean user folder, in Blender 3.4 or the bpy module.
#   run_headless.sh blender BLENDER SCRIPT ARGS...   (the program, --background)
#   run_headless.sh bpy PYTHON SCRIPT ARGS...         (a Python with the bpy module)
set -euo pipefail
mode=$1 program=$2 script=$3
shift 3
if ! command -v "$program" >/dev/null 2>&1; then
  echo "run_headless: '$program' not found: scripts/test.sh installs Blender and the bpy venv" >&2
  exit 1
fi
user=$(mktemp -d)
trap 'rm -rf "$user"' EXIT  # so no exec below: the trap cleans up after the run
# Blender 4.2+ keeps extensions (and the wheels they bring) in BLENDER_USER_EXTENSIONS.
export BLENDER_USER_SCRIPTS=$user/scripts BLENDER_USER_CONFIG=$user/config BLENDER_USER_DATAFILES=$user/datafiles \
  BLENDER_USER_EXTENSIONS=$user/extensions
case $mode in
  # Debian's Blender embeds the system Python 3.11; a pyenv Python first on PATH (as on these
  # machines) would hand it another interpreter's library path, without python3-numpy.
  blender) program=$(command -v "$program")
           env -u PYENV_VERSION -u PYENV_DIR PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
             "$program" -b --factory-startup --python-exit-code 1 --python "$script" -- "$@" ;;
  bpy) "$program" "$script" "$@" ;;
  *) echo "run_headless: unknown mode $mode" >&2; exit 2 ;;
esac
