#!/usr/bin/env bash
# End-to-end tests of the FMU and the C API:
#   1. a Python venv at .venv with fmpy, pytest, numpy (created on first use;
#      matplotlib is optional),
#   2. the FMUs (fmu/build.sh: cargo build --release + packaging of the
#      FMI 2.0 weirsph.fmu and the FMI 3.0 weirsph-fmi3.fmu),
#   2b. the FMI 3.0 C client tests/c/fmi3_client.c (gcc, against fmpy's
#      official FMI 3.0 headers) on the unpacked FMI 3.0 FMU,
#   2c. seeded random FMI 3.0 call sequences (tests/c/fmi3_random.c,
#      WEIRSPH_FMI3_SEQUENCES, 2000 by default) checked against the client's
#      own FMI 3.0 Co-Simulation state table, batches in forked children,
#   3. the C example (gcc), run, and run under valgrind --leak-check=full
#      when valgrind is installed,
#   4. the FMI 2.0 conformance client tests/c/fmi2_client.c (gcc, against
#      fmpy's FMI 2.0 headers, tests/c/run.sh), then the same client and the
#      win64 FMU binary under wine, compared bit for bit (tests/win64/run.sh;
#      skipped with one line when MinGW-w64, the rust target or wine is
#      missing: tests/win64/setup.sh installs them),
#   5. the Python package (tests/python/run_wheel.sh: the wheel built from
#      the repository, installed into the venv, pytest tests/python_pkg, the
#      package example),
#   6. pytest tests/python (fmpy), extra arguments are passed to pytest.
# Usage: tests/python/run.sh [PYTEST_ARGS...]
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$ROOT"
TARGET="${CARGO_TARGET_DIR:-$ROOT/target}"
case "$TARGET" in /*) ;; *) TARGET="$ROOT/$TARGET" ;; esac
VENV="${WEIRSPH_VENV:-$ROOT/.venv}"
PY="$VENV/bin/python"
FMU="$TARGET/fmu/weirsph.fmu"
FMU3="$TARGET/fmu/weirsph-fmi3.fmu"

step() { printf '\n== %s\n' "$*"; }

step "Python environment ($VENV)"
[ -x "$PY" ] || python3 -m venv "$VENV"
"$PY" -m pip install --quiet -r tests/python/requirements.txt
"$PY" -c "import matplotlib" 2>/dev/null \
  || echo "matplotlib not installed (optional: the examples then write CSV instead of plots)"

step "FMU"
fmu/build.sh "$FMU"

step "FMI 3.0 C client"
UNPACKED="$TARGET/fmi3_unpacked"
rm -rf "$UNPACKED"
"$PY" -c "import sys, zipfile; zipfile.ZipFile(sys.argv[1]).extractall(sys.argv[2])" "$FMU3" "$UNPACKED"
HEADERS="$("$PY" -c 'import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), "c-code"))')"
mkdir -p "$TARGET/c"
gcc -std=c11 -Wall -Wextra -Werror -O1 -I"$HEADERS" tests/c/fmi3_client.c \
  -o "$TARGET/c/fmi3_client" -ldl -lm
"$TARGET/c/fmi3_client" "$UNPACKED" 2> "$TARGET/c/fmi3_client.log" \
  || { cat "$TARGET/c/fmi3_client.log"; exit 1; }

step "FMI 3.0 random call sequences (C)"
SEQUENCES3="${WEIRSPH_FMI3_SEQUENCES:-2000}"
gcc -std=c99 -D_DEFAULT_SOURCE -O1 -Wall -Wextra -Werror -I"$HEADERS" tests/c/fmi3_random.c \
  -o "$TARGET/c/fmi3_random" -ldl -lm
start=$(date +%s%N)
"$TARGET/c/fmi3_random" "$UNPACKED" 17 "$SEQUENCES3" 250 2> "$TARGET/c/fmi3_random.log" \
  || { cat "$TARGET/c/fmi3_random.log"; exit 1; }
ms=$(( ($(date +%s%N) - start) / 1000000 ))
awk -v ms="$ms" '/calls checked/ { c += $4; r += $7 } END {
  printf "fmi3_random: %d calls checked (%d of them refusals) in %d.%03d s\n", c, r, ms / 1000, ms % 1000 }' \
  "$TARGET/c/fmi3_random.log"
tail -n 1 "$TARGET/c/fmi3_random.log"

step "C example"
make -s -C examples/c build LIBDIR="$TARGET/release" OUT="$TARGET/c"
"$TARGET/c/weirsph_example" > "$TARGET/c/weirsph_example.log" \
  || { cat "$TARGET/c/weirsph_example.log"; exit 1; }
tail -n 4 "$TARGET/c/weirsph_example.log"
if command -v valgrind > /dev/null; then
  step "C example under valgrind"
  valgrind --quiet --leak-check=full --num-callers=50 --error-exitcode=1 \
    --suppressions=examples/c/valgrind.supp "$TARGET/c/weirsph_example" > /dev/null
  echo "valgrind: no leaks, no errors"
else
  step "valgrind not installed: skipping the leak check of the C example"
fi

step "FMI 2.0 conformance client (C, native)"
bash tests/c/run.sh "$FMU" "$PY" "$TARGET/c/fmi2"

step "win64 FMU under wine"
bash tests/win64/run.sh "$PY"

step "Python package: wheel, pytest tests/python_pkg, package example"
WEIRSPH_VENV="$VENV" bash tests/python/run_wheel.sh

step "system: SSP under fmpy and libcosim, Dask ensemble"
WEIRSPH_FMU="$FMU" bash tests/system/run.sh "$PY"

step "pytest (fmpy)"
WEIRSPH_FMU="$FMU" WEIRSPH_FMU3="$FMU3" "$PY" -m pytest -q -p no:cacheprovider tests/python "$@"
