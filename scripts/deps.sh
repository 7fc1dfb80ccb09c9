#!/usr/bin/env bash
# Installs what Rilievo needs to build and test, from Debian's packages, only when missing.
# Safe to run again: packages already present are left alone.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config ccache
  libeigen3-dev libopenmesh-dev libsuitesparse-dev libcgal-dev libgmp-dev libmpfr-dev
  nlohmann-json3-dev libcli11-dev libgtest-dev libpng-dev
  libopenvdb-dev libboost-iostreams-dev libmeshoptimizer-dev lib3mf-dev prusa-slicer admesh
  libopenblas0-pthread
  python3-dev python3-venv python3-numpy pybind11-dev
  blender xvfb xauth libgl1-mesa-dri
  clang libclang-rt-14-dev libomp-14-dev
)

missing=()
for package in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" || missing+=("$package")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "deps: all ${#packages[@]} packages present"
  exit 0
fi

sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo_cmd=(sudo)
fi
echo "deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
