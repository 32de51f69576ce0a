#!/usr/bin/env bash
# The whole test suite, with all set-up, on a fresh Debian machine with Rust
# and Python 3.11: Rust unit + integration tests, then the C example and the
# FMU tests with fmpy in a Python venv (tests/python/run.sh installs it).
set -euo pipefail
cd "$(dirname "$0")/.."
echo "== cargo build (release)"
cargo build --release --all-targets
echo "== cargo test (release)"
cargo test --release --all-targets
if [ -f tests/python/run.sh ]; then
  echo "== C example, FMU and fmpy tests"
  bash tests/python/run.sh
fi
echo "== all tests passed"
