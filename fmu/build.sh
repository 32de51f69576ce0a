#!/usr/bin/env bash
# Builds the FMI 2.0 Co-Simulation FMU: target/fmu/weirsph.fmu
#   fmu/build.sh [OUT.fmu]
# Runs `cargo build --release`, then packages target/release/libweirsph.so
# with `weirsph fmu --out OUT`.
set -euo pipefail
cd "$(dirname "$0")/.."
TARGET="${CARGO_TARGET_DIR:-target}"
OUT="${1:-$TARGET/fmu/weirsph.fmu}"
cargo build --release --quiet
"$TARGET/release/weirsph" fmu --out "$OUT"
