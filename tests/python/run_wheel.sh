#!/usr/bin/env bash
# The Python package end to end: builds the wheel from the repository
# (python/build_wheel.sh: cargo build --release, the FMUs, pip wheel into
# target/wheel), installs it into the venv with its pinned runtime
# dependencies, and runs pytest tests/python_pkg against the installed
# package; then the package example. Extra arguments go to pytest.
# Usage: tests/python/run_wheel.sh [PYTEST_ARGS...]   (venv: WEIRSPH_VENV or .venv)
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$ROOT"
TARGET="${CARGO_TARGET_DIR:-$ROOT/target}"
case "$TARGET" in /*) ;; *) TARGET="$ROOT/$TARGET" ;; esac
VENV="${WEIRSPH_VENV:-$ROOT/.venv}"
PY="$VENV/bin/python"

step() { printf '\n== %s\n' "$*"; }

[ -x "$PY" ] || python3 -m venv "$VENV"
"$PY" -c "import cffi, numpy, pytest, fmpy; assert cffi.__version__ == '1.17.1'" 2>/dev/null \
  || "$PY" -m pip install --quiet cffi==1.17.1 numpy pytest fmpy

step "Python wheel (python/build_wheel.sh)"
start=$(date +%s)
WHEEL="$(bash python/build_wheel.sh "$PY" | tail -n 1)"
echo "$(basename "$WHEEL"): $(du -k "$WHEEL" | cut -f1) kB, built in $(( $(date +%s) - start )) s"
"$PY" -m pip install --quiet --force-reinstall --no-deps "$WHEEL"

step "pytest tests/python_pkg (the installed package)"
REPORT="$TARGET/wheel/measurements.txt"
rm -f "$REPORT"
# Run from a folder outside the repository, so `import weirsph` can only
# find the installed wheel, never python/weirsph.
( cd "$TARGET/wheel" && CARGO_TARGET_DIR="$TARGET" WEIRSPH_PY_REPORT="$REPORT" \
    "$PY" -m pytest -q -p no:cacheprovider "$ROOT/tests/python_pkg" "$@" )
cat "$REPORT"

step "package example"
( cd "$TARGET/wheel" && "$PY" "$ROOT/examples/python/package_example.py" | tail -n 4 )
