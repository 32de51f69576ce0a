#!/usr/bin/env bash
# Builds the FMI 2.0 Co-Simulation FMU target/fmu/weirsph.fmu and, beside it,
# the FMI 3.0 one target/fmu/weirsph-fmi3.fmu (OUT.fmu → OUT-fmi3.fmu).
#   fmu/build.sh [OUT.fmu]
#   WEIRSPH_PLATFORMS=linux64,win64 fmu/build.sh [OUT.fmu]
# Runs `cargo build --release` (and, for win64, `cargo build --release
# --lib --target x86_64-pc-windows-gnu`, linked by MinGW-w64 as set in
# .cargo/config.toml), then packages the libraries with
# `weirsph fmu --out OUT --platforms LIST` (WEIRSPH_PLATFORMS, default
# linux64). If a requested platform cannot be built, it says what to
# install, still writes the linux64 FMU, and exits 1.
set -euo pipefail
cd "$(dirname "$0")/.."
TARGET="${CARGO_TARGET_DIR:-target}"
OUT="${1:-$TARGET/fmu/weirsph.fmu}"
PLATFORMS="${WEIRSPH_PLATFORMS:-linux64}"
WIN_TRIPLE=x86_64-pc-windows-gnu
cargo build --release --quiet

package() { # PLATFORMS
  "$TARGET/release/weirsph" fmu --out "$OUT" --platforms "$1"
}

win64_failed=""
case ",$PLATFORMS," in
  *,win64,*)
    if ! command -v x86_64-w64-mingw32-gcc > /dev/null \
      || [ ! -d "$(rustc --print sysroot)/lib/rustlib/$WIN_TRIPLE" ]; then
      win64_failed="the MinGW-w64 toolchain is missing"
    elif ! cargo build --release --quiet --lib --target "$WIN_TRIPLE"; then
      win64_failed="cargo build --release --lib --target $WIN_TRIPLE failed"
    fi
    ;;
esac
if [ -n "$win64_failed" ]; then
  echo "fmu/build.sh: win64: $win64_failed. Install it with" >&2
  echo "  rustup target add $WIN_TRIPLE && apt-get install gcc-mingw-w64-x86-64   (or tests/win64/setup.sh)" >&2
  echo "then build with: cargo build --release --lib --target $WIN_TRIPLE (or WEIRSPH_PLATFORMS=$PLATFORMS fmu/build.sh)" >&2
  package linux64
  echo "fmu/build.sh: wrote $OUT for linux64 only" >&2
  exit 1
fi
package "$PLATFORMS"
