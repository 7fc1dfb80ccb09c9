#!/usr/bin/env bash
# The wheel's tests (test_wheel.py, tests/python) in a fresh venv of the wheel's Python with only the wheel, its
# NumPy, pytest and the Laplacian oracle (robust-laplacian, SciPy) installed; with `batch`, rilievo-batch's tests (test_batch.py) with the wheel's batch extra.
#   run_wheel_tests.sh PYTHON DIST_DIR TAG VENV [batch]   e.g. /usr/bin/python3 build/dist cp311 build/wheel-test-cp311
set -euo pipefail
python=$1 dist=$2 tag=$3 venv=$4 extra=${5:-}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
wheel=$(ls "$dist"/rilievo-*-"$tag"-"$tag"-manylinux*.whl 2>/dev/null | head -1 || true)
[ -n "$wheel" ] || { echo "run_wheel_tests: no $tag wheel in $dist: scripts/package.sh makes it" >&2; exit 1; }
rm -rf "$venv"
"$python" -m venv "$venv"
venv=$(cd "$venv" && pwd)
"$venv/bin/pip" install --quiet --disable-pip-version-check "$wheel${extra:+[$extra]}" pytest robust-laplacian scipy 2>&1 | sed '/^WARNING: Location .* is ignored/d'
"$venv/bin/python" -c "import rilievo" || { echo "run_wheel_tests: $wheel did not install" >&2; exit 1; }
echo "run_wheel_tests: $(basename "$wheel") in $venv ($("$venv/bin/python" --version))"
unset RILIEVO_MODULE_DIR  # the installed module, never a build tree's
cd "$venv"  # nothing of the source tree on the path; the venv's commands on the PATH, as activated
export PATH=$venv/bin:$PATH
case $extra in
  # This package's own tests, and the module's contract (tests/python) on the installed module.
  "") exec "$venv/bin/python" -m pytest -q -p no:cacheprovider "$here/test_wheel.py" "$here/../python/test_module.py" ;;
  batch) exec "$venv/bin/python" -m pytest -q -p no:cacheprovider "$here/test_batch.py" ;;
  *) echo "run_wheel_tests: no tests for the extra '$extra'" >&2; exit 2 ;;
esac
