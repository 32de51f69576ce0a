#!/usr/bin/env bash
# Builds the weirsph Python wheel from the repository:
#   1. the native library and the FMUs (fmu/build.sh: cargo build --release,
#      then target/fmu/weirsph.fmu and weirsph-fmi3.fmu),
#   2. a staged copy of python/ in $TARGET/wheel/stage with, in
#      weirsph/_native/, libweirsph.so, the header include/weirsph.h (the
#      cffi bindings are read from it at import) and the two FMUs, and
#      weirsph/_version.py set to the crate's version,
#   3. `pip wheel` of the stage (build isolation: the pinned setuptools and
#      wheel of python/pyproject.toml come from PyPI) into $TARGET/wheel.
# Usage: python/build_wheel.sh [PYTHON]   (default: python3)
# Prints the wheel's path on its last line.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
cd "$ROOT"
PY="${1:-python3}"
TARGET="${CARGO_TARGET_DIR:-$ROOT/target}"
case "$TARGET" in /*) ;; *) TARGET="$ROOT/$TARGET" ;; esac
OUT="$TARGET/wheel"
STAGE="$OUT/stage"

fmu/build.sh "$TARGET/fmu/weirsph.fmu" > /dev/null
VERSION="$(sed -n 's/^version = "\(.*\)"/\1/p' Cargo.toml | head -n 1)"

rm -rf "$STAGE"
mkdir -p "$STAGE"
cp -r python/pyproject.toml python/setup.py python/README.md python/weirsph "$STAGE/"
find "$STAGE" -name __pycache__ -prune -exec rm -rf {} +
NATIVE="$STAGE/weirsph/_native"
mkdir -p "$NATIVE"
cp "$TARGET/release/libweirsph.so" include/weirsph.h \
  "$TARGET/fmu/weirsph.fmu" "$TARGET/fmu/weirsph-fmi3.fmu" "$NATIVE/"
printf '# Written by python/build_wheel.sh from Cargo.toml.\n__version__ = "%s"\n' \
  "$VERSION" > "$STAGE/weirsph/_version.py"

rm -f "$OUT"/weirsph-*.whl
"$PY" -m pip wheel --quiet --no-deps --wheel-dir "$OUT" "$STAGE"
rm -rf "$STAGE"
ls "$OUT"/weirsph-"$VERSION"-py3-none-*.whl
