#!/usr/bin/env bash
# System tests (issue #14): gate_weir.ssp under fmpy's SSP support and
# libcosim, and the Dask ensemble against a serial loop.
#   tests/system/run.sh [PYTHON] [PYTEST_ARGS...]
# PYTHON: the venv's interpreter with tests/python/requirements.txt
# installed (tests/python/run.sh passes its own); the weirsph FMU is
# $WEIRSPH_FMU or target/fmu/weirsph.fmu (fmu/build.sh). The gate FMU is
# compiled by the tests themselves (gcc, fmpy's FMI 2.0 headers).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$ROOT"
PY="${1:-$ROOT/.venv/bin/python}"
shift || true
start=$(date +%s)
"$PY" -m pytest -q -p no:cacheprovider tests/system "$@"
echo "system tests: $(( $(date +%s) - start )) s"
