#!/usr/bin/env bash
# Builds the FMI 2.0 Co-Simulation FMU target/fmu/weirsph.fmu and, beside it,
# the FMI 3.0 one target/fmu/weirsph-fmi3.fmu (OUT.fmu → OUT-fmi3.fmu).
#   fmu/build.sh [OUT.fmu]
# Runs `cargo build --release`, then packages target/release/libweirsph.so
# with `weirsph fmu --out OUT` (falls back to the package_fmu example while
# the CLI verb is not wired).
set -euo pipefail
cd "$(dirname "$0")/.."
TARGET="${CARGO_TARGET_DIR:-target}"
OUT="${1:-$TARGET/fmu/weirsph.fmu}"
cargo build --release --quiet
if "$TARGET/release/weirsph" fmu --out "$OUT" 2>"$TARGET/fmu-cli.err"; then
  :
elif grep -qE "unknown verb|unrecognized subcommand" "$TARGET/fmu-cli.err"; then
  cargo run --release --quiet --example package_fmu -- --out "$OUT" \
    --cdylib "$TARGET/release/libweirsph.so"
else
  cat "$TARGET/fmu-cli.err" >&2
  exit 1
fi
