#!/usr/bin/env bash
# What a user installs, built into DIR from this checkout:
#   rilievo-VERSION-cp311-cp311-manylinux_*.whl   pip install, Blender 4.2–5.0 (Python 3.11)
#   rilievo-VERSION-cp313-cp313-manylinux_*.whl   pip install, Blender 5.1+ (Python 3.13)
#   rilievo-VERSION-linux_x64.zip                  the Blender extension, carrying both wheels
#   rilievo_addon-VERSION-legacy-linux_x64.zip     the legacy add-on zip: the cp311 module inside
# Each wheel is built by scikit-build-core from the one CMake build (pyproject.toml), then made
# self-contained by auditwheel; Blender's own extension tool (from the bpy package) builds and
# validates the extension. Scratch work goes to BUILD/package (RILIEVO_BUILD_DIR, default build/).
#   scripts/package.sh DIR
# Without a CPython 3.13 (pyenv's, or python3.13 on the PATH; RILIEVO_PYTHON313 names one) the
# cp313 wheel is skipped, saying so, and the extension carries the cp311 wheel alone.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out=${1:?usage: package.sh DIR}
mkdir -p "$out"
out=$(cd "$out" && pwd)
build=${RILIEVO_BUILD_DIR:-$root/build}
mkdir -p "$build"
build=$(cd "$build" && pwd)  # the steps below change directory: a relative one would move with them
work=$build/package
jobs=${RILIEVO_JOBS:-$(nproc)}
mkdir -p "$work"
version=$(sed -n 's/^project(rilievo VERSION \([0-9.]*\).*/\1/p' "$root/CMakeLists.txt")

# A venv of build tools per Python (Debian's Python refuses a global pip); reused when complete
# (extra requirements are checked by name).
tools() {
  local python=$1 venv=$2
  shift 2
  if [ -x "$venv/bin/python" ] && "$venv/bin/python" -c "import scikit_build_core, pybind11, build" 2>/dev/null &&
     { [ $# -eq 0 ] || [ "$("$venv/bin/python" -m pip show "${@%%[=<>]*}" 2>/dev/null | grep -c '^Name:')" -eq $# ]; }; then
    return
  fi
  "$python" -m venv --clear "$venv"
  # (this machine's pip configuration names local indexes that may be absent: not worth a line each)
  "$venv/bin/pip" install --quiet --disable-pip-version-check "scikit-build-core==1.2.*" "pybind11==3.1.*" "build==1.*" "$@" \
    2>&1 | sed '/^WARNING: Location .* is ignored/d'
}

# The compiles of the core are the same for both wheels and for scripts/build.sh's build:
# ccache makes them once (the generator build.sh's build was made with, so the command lines match).
# The same compiler by the same name too (Debian's Python would otherwise hand CMake its own
# x86_64-linux-gnu-g++, and ccache would see another compiler).
generator=$(sed -n 's/^CMAKE_GENERATOR:INTERNAL=//p' "$build/CMakeCache.txt" 2>/dev/null)
export CMAKE_GENERATOR="${generator:-Ninja}" CMAKE_BUILD_PARALLEL_LEVEL=$jobs CC=${CC:-/usr/bin/cc} CXX=${CXX:-/usr/bin/c++}
if command -v ccache >/dev/null; then export CMAKE_CXX_COMPILER_LAUNCHER=ccache; fi

# The manylinux policy counts zlib as the system's, so auditwheel leaves libpng needing the
# system's libz.so.1; the wheel carries its own copy too, so that it needs nothing but glibc,
# libstdc++ and libgcc.
vendor_zlib() {
  local wheel=$1 unpacked=$work/unpacked
  rm -rf "$unpacked" && mkdir -p "$unpacked"
  "$work/tools-cp311/bin/python" -m wheel unpack --dest "$unpacked" "$wheel" >/dev/null
  local root libs users zlib name
  root=$(ls -d "$unpacked"/rilievo-*)
  libs=$(ls -d "$root"/rilievo.libs)
  # (grep reads all of patchelf's list: -q would stop at the match, and patchelf, cut off by
  # SIGPIPE, would fail the pipeline under pipefail, so a user of zlib went unseen now and then)
  users=$(cd "$root" && for f in rilievo.libs/* rilievo/*.so rilievo/bin/*; do
            "$work/tools-cp311/bin/patchelf" --print-needed "$f" 2>/dev/null | grep -x libz.so.1 >/dev/null && echo "$f"; done || true)
  [ -n "$users" ] || return 0
  zlib=$(ldconfig -p | sed -n 's|.*libz.so.1 (libc6,x86-64) => ||p' | head -1)
  name=libz-$(sha256sum "$zlib" | cut -c1-8).so.1
  cp "$(readlink -f "$zlib")" "$libs/$name"
  "$work/tools-cp311/bin/patchelf" --set-soname "$name" "$libs/$name"
  for f in $users; do
    "$work/tools-cp311/bin/patchelf" --replace-needed libz.so.1 "$name" "$root/$f"
    case $f in  # auditwheel gave no RUNPATH to a vendored library that needed only the system's
      rilievo.libs/*) [ -n "$("$work/tools-cp311/bin/patchelf" --print-rpath "$root/$f")" ] ||
                        "$work/tools-cp311/bin/patchelf" --set-rpath '$ORIGIN' "$root/$f" ;;
    esac
  done
  rm "$wheel"
  "$work/tools-cp311/bin/python" -m wheel pack --dest-dir "$(dirname "$wheel")" "$root" >/dev/null
  echo "package: zlib vendored as rilievo.libs/$name for $(echo $users | tr '\n' ' ')"
}

wheel() {
  local tag=$1 python=$2 venv=$work/tools-$1
  shift 2
  echo "package: the $tag wheel, with $("$python" --version) ($python)"
  tools "$python" "$venv" "$@"
  rm -rf "$work/raw-$tag"
  "$venv/bin/python" -m build --wheel --no-isolation --outdir "$work/raw-$tag" \
    -C "build-dir=$work/build-$tag" "$root" > "$work/build-$tag.log" 2>&1 ||
    { tail -40 "$work/build-$tag.log" >&2; echo "package: the $tag wheel failed to build (log: $work/build-$tag.log)" >&2; exit 1; }
  # Vendors what is still linked dynamically (OpenMesh, METIS, OpenBLAS and its Fortran runtime,
  # libgomp) into rilievo.libs/ and gives the wheel the lowest manylinux tag its symbols allow.
  rm -f "$out"/rilievo-"$version"-"$tag"-*.whl
  PATH=$work/tools-cp311/bin:$PATH auditwheel repair --wheel-dir "$out" "$work/raw-$tag"/rilievo-*.whl \
    > "$work/repair-$tag.log" 2>&1 || { cat "$work/repair-$tag.log" >&2; exit 1; }
  local repaired
  repaired=$(ls "$out"/rilievo-"$version"-"$tag"-*manylinux*.whl)
  vendor_zlib "$repaired"
  PATH=$work/tools-cp311/bin:$PATH auditwheel show "$repaired" | tee "$work/auditwheel-show-$tag.txt"
  if grep -q "external shared libraries" "$work/auditwheel-show-$tag.txt"; then
    echo "package: auditwheel still finds external libraries in $(basename "$repaired")" >&2
    exit 1
  fi
  echo "package: $(basename "$repaired"): $(du -k "$repaired" | cut -f1) KiB"
}

# The versions these scripts were made with; pyproject.toml's build-system asks for less.
wheel cp311 /usr/bin/python3 "auditwheel==6.8.*" "patchelf==0.19.*" "wheel==0.48.*"  # its auditwheel repairs both wheels
py313=$("$root/scripts/python313.sh")
if [ -n "$py313" ] && [ -x "$py313" ]; then
  wheel cp313 "$py313"
else
  echo "package: SKIPPED the cp313 wheel: no CPython 3.13 here (pyenv versions, python3.13, RILIEVO_PYTHON313);" \
       "the extension carries the cp311 wheel only (Blender 4.2–5.0)"
fi

# The legacy add-on zip (Preferences > Add-ons > Install…, for Blender 3.4–4.1 on Python 3.11):
# the add-on's sources with the cp311 wheel's module and its vendored libraries in libs/.
legacy=$work/legacy
rm -rf "$legacy" && mkdir -p "$legacy/rilievo/libs" "$legacy/wheel"
(cd "$legacy/wheel" && "$work/tools-cp311/bin/python" -m zipfile -e "$(ls "$out"/rilievo-"$version"-cp311-*manylinux*.whl)" .)
cp "$root"/addon/rilievo/*.py "$root/addon/rilievo/blender_manifest.toml" "$legacy/rilievo/"
cp "$legacy"/wheel/rilievo/_rilievo.*.so "$legacy/rilievo/"
cp "$legacy"/wheel/rilievo.libs/* "$legacy/rilievo/libs/"
"$work/tools-cp311/bin/patchelf" --set-rpath '$ORIGIN/libs' "$legacy"/rilievo/_rilievo.*.so
rm -f "$out/rilievo_addon-$version-legacy-linux_x64.zip"
(cd "$legacy" && "$work/tools-cp311/bin/python" -m zipfile -c "$out/rilievo_addon-$version-legacy-linux_x64.zip" rilievo)

# The extension: the add-on's sources and the wheels, the manifest naming them. Blender's
# extension tool comes with the bpy module (the same venv scripts/test.sh uses).
"$root/scripts/bpy_venv.sh" "$build/venv" >/dev/null
blender_ext=$(find "$build/venv/lib" -path '*/addons_core/bl_pkg/cli/blender_ext.py' | head -1)
[ -n "$blender_ext" ] || { echo "package: no blender_ext.py in the bpy module of $build/venv" >&2; exit 1; }
stage=$work/extension/rilievo
rm -rf "$work/extension"
mkdir -p "$stage/wheels"
cp "$root"/addon/rilievo/*.py "$stage/"
cp "$out"/rilievo-"$version"-cp3*-*manylinux*.whl "$stage/wheels/"
wheels=$(cd "$stage" && ls wheels/*.whl | sed 's|.*|"./&"|' | paste -sd, | sed 's/,/, /g')
sed "s|^# scripts/package.sh adds the engine's wheels here.*|wheels = [$wheels]|" "$root/addon/rilievo/blender_manifest.toml" \
  > "$stage/blender_manifest.toml"
grep -q '^wheels = \[' "$stage/blender_manifest.toml" || { echo "package: no wheels line in the manifest" >&2; exit 1; }
rm -f "$out/rilievo-$version-linux_x64.zip"
"$build/venv/bin/python" "$blender_ext" build --source-dir "$stage" --output-dir "$out" --split-platforms
"$build/venv/bin/python" "$blender_ext" validate "$out/rilievo-$version-linux_x64.zip"
echo "package: in $out:"; (cd "$out" && ls -s --block-size=K rilievo*-"$version"-*)
