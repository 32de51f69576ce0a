#!/usr/bin/env bash
# Installs what the win64 FMU build and its test under wine need (Debian,
# as root): the rust target, the MinGW-w64 cross compiler, wine.
#   tests/win64/setup.sh && tests/win64/run.sh .venv/bin/python
set -euo pipefail
rustup target add x86_64-pc-windows-gnu
SUDO=""
[ "$(id -u)" = 0 ] || SUDO=sudo
$SUDO apt-get update -q
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q gcc-mingw-w64-x86-64 wine64
echo "win64 toolchain and wine installed: x86_64-w64-mingw32-gcc, rust target x86_64-pc-windows-gnu, $(wine --version 2>/dev/null || echo wine)"
