#!/usr/bin/env bash
# Prints a CPython 3.13 to build and test the cp313 wheel with (Blender 5.1+ runs 3.13), or nothing:
# RILIEVO_PYTHON313 when set, else pyenv's newest 3.13, else python3.13 on the PATH.
set -euo pipefail
found=
if [ -n "${RILIEVO_PYTHON313:-}" ]; then
  found=$RILIEVO_PYTHON313
elif command -v pyenv >/dev/null; then
  found=$(ls -d "$(pyenv root)"/versions/3.13*/bin/python 2>/dev/null | sort -V | tail -1 || true)
fi
[ -n "$found" ] || found=$(command -v python3.13 || true)
if [ -n "$found" ] && ! "$found" -c 'import sys; assert sys.version_info[:2] == (3, 13)' 2>/dev/null; then
  echo "python313: $found is not a working CPython 3.13" >&2
  found=
fi
echo "$found"
