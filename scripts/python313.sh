#!/usr/bin/env bash
# Prints a CPython 3.13 to build and test the cp313 wheel with (Blender 5.1+ runs 3.13), or nothing:
# RILIEVO_PYTHON313 when set, else pyenv's newest 3.13, else python3.13 on the PATH.
set -euo pipefail
if [ -n "${RILIEVO_PYTHON313:-}" ]; then echo "$RILIEVO_PYTHON313"; exit 0; fi
if command -v pyenv >/dev/null; then
  found=$(ls -d "$(pyenv root)"/versions/3.13*/bin/python 2>/dev/null | sort -V | tail -1 || true)
  if [ -n "$found" ]; then echo "$found"; exit 0; fi
fi
command -v python3.13 || true
