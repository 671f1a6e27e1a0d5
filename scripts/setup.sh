#!/usr/bin/env bash
# Installs the Debian 12 packages flexvi builds on, then configures and builds it in build/.
set -euo pipefail
cd "$(dirname "$0")/.."
PACKAGES="build-essential cmake ninja-build pkg-config libopencv-dev libeigen3-dev libceres-dev
  libcli11-dev nlohmann-json3-dev libgtest-dev libbenchmark-dev python3 gnuplot-nox"
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
missing=""
for p in $PACKAGES; do dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"; done
if [ -n "$missing" ]; then
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq $missing
fi
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
