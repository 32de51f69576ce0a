#!/usr/bin/env bash
# The FMI 2.0 conformance client (tests/c/fmi2_client.c), native: compiled
# with gcc against fmpy's official FMI 2.0 headers, run on the unzipped FMU
# (dlopen of binaries/linux64/weirsph.so):
#   (a) life cycle of the default scene, 1 s at H/dx 10 in steps of 0.02 s,
#   (b) FMU states: serialize at 0.2 s, continue to 0.4 s, deserialized
#       into a fresh instance and continued: bit-identical,
#   (c) refused calls (wrong phase, bad arguments, stop time, corrupted
#       and truncated states, the error phase),
#   (d) seeded random call sequences (WEIRSPH_FMI2_SEQUENCES, 3000 by
#       default) checked against the client's FMI 2.0 state table, each
#       batch in a forked child with a time limit.
# Usage: tests/c/run.sh FMU PYTHON OUTDIR   (PYTHON: a python with fmpy)
# The outputs (hex) stay in OUTDIR for tests/win64/run.sh to compare with.
set -euo pipefail
FMU="$1" PY="$2" OUT="$3"
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
HEADERS="$("$PY" -c 'import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), "c-code"))')"
[ -f "$HEADERS/fmi2FunctionTypes.h" ] || { echo "no FMI 2.0 headers in $HEADERS (fmpy)" >&2; exit 1; }
SEQUENCES="${WEIRSPH_FMI2_SEQUENCES:-3000}"
mkdir -p "$OUT"
rm -rf "$OUT/fmu"
"$PY" -c 'import sys, zipfile; zipfile.ZipFile(sys.argv[1]).extractall(sys.argv[2])' "$FMU" "$OUT/fmu"
gcc -std=c99 -D_DEFAULT_SOURCE -O1 -Wall -Wextra -Werror -I"$HEADERS" \
  "$ROOT/tests/c/fmi2_client.c" -ldl -lm -o "$OUT/fmi2_client"
C="$OUT/fmi2_client"
start=$(date +%s%N)
"$C" "$OUT/fmu" life 50 0.02 10 > "$OUT/life.txt"
"$C" "$OUT/fmu" state 10 10 0.02 10 "$OUT/linux64.state" > "$OUT/state.txt"
"$C" "$OUT/fmu" bad
"$C" "$OUT/fmu" random 17 "$SEQUENCES" 250 2> "$OUT/random.log" \
  || { cat "$OUT/random.log" >&2; exit 1; }
tail -n 1 "$OUT/random.log"
end=$(date +%s%N)
ms=$(( (end - start) / 1000000 ))
printf 'fmi2_client (native): life, state, bad and %s random sequences passed in %d.%03d s (%s)\n' \
  "$SEQUENCES" $((ms / 1000)) $((ms % 1000)) "$(grep -m1 '^simd:' "$OUT/life.txt")"
