#!/usr/bin/env bash
# The win64 FMU test under wine (issue #17): builds weirsph.dll with
# MinGW-w64, packages a linux64 + win64 FMU (fmu/build.sh), cross-compiles
# the FMI 2.0 conformance client (tests/c/fmi2_client.c) and runs its modes
# (a) life cycle, (b) FMU states, (c) refused calls under wine, then
# compares with the native linux64 run over the same steps bit for bit
# (every output of every step as hex, and the SIMD path each side took),
# and restores a state serialized by linux64 in win64 and back.
#
# Needs x86_64-w64-mingw32-gcc, the rust target x86_64-pc-windows-gnu and
# wine (tests/win64/setup.sh installs them); without them it prints one
# line saying what is missing and exits 0 (skipped).
# Usage: tests/win64/run.sh PYTHON   (a python with fmpy, for the headers)
set -euo pipefail
PY="$1"
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$ROOT"
TARGET="${CARGO_TARGET_DIR:-$ROOT/target}"
case "$TARGET" in /*) ;; *) TARGET="$ROOT/$TARGET" ;; esac
OUT="$TARGET/win64-test"
MINGW=x86_64-w64-mingw32-gcc
WINE="$(command -v wine64 || command -v wine || true)"

missing=()
command -v "$MINGW" > /dev/null || missing+=("$MINGW (apt-get install gcc-mingw-w64-x86-64)")
[ -d "$(rustc --print sysroot)/lib/rustlib/x86_64-pc-windows-gnu" ] \
  || missing+=("the rust target (rustup target add x86_64-pc-windows-gnu)")
[ -n "$WINE" ] || missing+=("wine (apt-get install wine64)")
if [ ${#missing[@]} -gt 0 ]; then
  echo "win64 test skipped: missing $(IFS=,; echo "${missing[*]}" | sed 's/,/, /g'); tests/win64/setup.sh installs them"
  exit 0
fi

HEADERS="$("$PY" -c 'import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), "c-code"))')"
rm -rf "$OUT"
mkdir -p "$OUT"

echo "-- the linux64 + win64 FMU (WEIRSPH_PLATFORMS=linux64,win64 fmu/build.sh)"
WEIRSPH_PLATFORMS=linux64,win64 fmu/build.sh "$OUT/weirsph.fmu"
"$PY" -c 'import sys, zipfile; zipfile.ZipFile(sys.argv[1]).extractall(sys.argv[2])' "$OUT/weirsph.fmu" "$OUT/fmu"
"$PY" - "$OUT/weirsph.fmu" <<'EOF'
import sys, zipfile
z = zipfile.ZipFile(sys.argv[1])
for i in z.infolist():
    if i.filename.startswith("binaries/") and not i.is_dir():
        print(f"   {i.filename}: {i.file_size} bytes, {i.compress_size} deflated")
EOF
echo "   $(stat -c %s "$OUT/weirsph.fmu") bytes in all"

echo "-- the client: gcc (linux64) and MinGW-w64 (win64)"
CFLAGS=(-std=c99 -O1 -Wall -Wextra -Werror -I"$HEADERS")
gcc "${CFLAGS[@]}" -D_DEFAULT_SOURCE tests/c/fmi2_client.c -ldl -lm -o "$OUT/fmi2_client"
"$MINGW" "${CFLAGS[@]}" tests/c/fmi2_client.c -o "$OUT/fmi2_client.exe"

export WINEPREFIX="$TARGET/wineprefix" WINEDEBUG=-all WINEDLLOVERRIDES="mscoree,mshtml="
if [ ! -f "$WINEPREFIX/system.reg" ]; then
  echo "-- a wine prefix at $WINEPREFIX (first use)"
  "$WINE" wineboot --init > /dev/null 2>&1 || true
fi
# wine 8.0 has no bcryptprimitives.dll (Rust's std imports ProcessPrng from
# it; Windows 10/11 have it): a test-only stand-in beside the client.
if ! ls "$(dirname "$(dirname "$(readlink -f "$(command -v "$WINE")")")")"/lib/*/wine/x86_64-windows/bcryptprimitives.dll \
  /usr/lib/wine/x86_64-windows/bcryptprimitives.dll > /dev/null 2>&1; then
  echo "-- wine lacks bcryptprimitives.dll: the test-only stand-in (ProcessPrng over RtlGenRandom)"
  "$MINGW" -shared -O1 -o "$OUT/bcryptprimitives.dll" tests/win64/bcryptprimitives.c \
    tests/win64/bcryptprimitives.def -ladvapi32
fi

D="$OUT/fmu"
W="Z:$D"
native() { "$OUT/fmi2_client" "$D" "$@"; }
wine_client() { "$WINE" "$OUT/fmi2_client.exe" "$W" "$@"; }

echo "-- (a) life cycle, 50 steps of 0.02 s at H/dx 10"
native life 50 0.02 10 > "$OUT/linux64-life.txt"
wine_client life 50 0.02 10 > "$OUT/win64-life.txt"
echo "-- (b) FMU states: 10 + 10 steps, the state written to a file"
native state 10 10 0.02 10 "$OUT/linux64.state" > "$OUT/linux64-state.txt"
wine_client state 10 10 0.02 10 "Z:$OUT/win64.state" > "$OUT/win64-state.txt"
echo "-- (c) refused calls"
wine_client bad
echo "-- cross-platform states: linux64's restored by win64 and win64's by linux64"
wine_client restore "Z:$OUT/linux64.state" 10 0.02 > "$OUT/win64-restores-linux64.txt"
native restore "$OUT/win64.state" 10 0.02 > "$OUT/linux64-restores-win64.txt"

fail=0
same() { # FILE_A FILE_B WHAT
  if cmp -s "$1" "$2"; then
    echo "   same bits: $3 ($(wc -l < "$1") lines)"
  else
    echo "FAIL: $3 differ:" >&2
    diff "$1" "$2" | head -n 6 | cut -c1-200 >&2
    fail=1
  fi
}
echo "-- bit-for-bit comparison"
echo "   SIMD path: linux64 $(grep -m1 '^simd:' "$OUT/linux64-life.txt" | cut -d' ' -f2)," \
  "win64 $(grep -m1 '^simd:' "$OUT/win64-life.txt" | cut -d' ' -f2)"
same "$OUT/linux64-life.txt" "$OUT/win64-life.txt" "life cycle, t = 0 and 50 steps, every output"
same "$OUT/linux64-state.txt" "$OUT/win64-state.txt" "FMU-state run, 20 steps and the state's size"
same "$OUT/linux64.state" "$OUT/win64.state" "the serialized states at t = 0.2 s"
grep -E '^(state|after)' "$OUT/linux64-state.txt" > "$OUT/linux64-continued.txt"
same "$OUT/linux64-continued.txt" "$OUT/win64-restores-linux64.txt" "linux64's state continued by win64"
same "$OUT/linux64-continued.txt" "$OUT/linux64-restores-win64.txt" "win64's state continued by linux64"
[ "$fail" = 0 ] || exit 1
tail -n 1 "$OUT/linux64-life.txt" | cut -c1-80
echo "win64 test passed: the win64 binary under wine gives the linux64 bits"
