#!/usr/bin/env bash
# Installs the build into a temporary prefix (cmake --install), then configures, builds and
# runs a separate CMake project against it (find_package(flexvi CONFIG REQUIRED), linking
# flexvi::flexvi), and runs the installed command line.
set -euo pipefail
BUILD=$(readlink -f "$1")
SRC=$(readlink -f "$2")
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
cmake --install "$BUILD" --prefix "$T/prefix" >"$T/install.log" || { cat "$T/install.log"; exit 1; }
test -f "$T/prefix/lib/cmake/flexvi/flexviConfig.cmake"
test -f "$T/prefix/include/flexvi/calib/mono_calibration.h"
cmake -S "$SRC" -B "$T/build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$T/prefix" >"$T/configure.log" \
  || { cat "$T/configure.log"; exit 1; }
cmake --build "$T/build" >"$T/build.log" || { cat "$T/build.log"; exit 1; }
"$T/build/consumer"
# The installed binary finds its shared libraries in the prefix (RPATH $ORIGIN/../lib).
"$T/prefix/bin/flexvi" --version
echo "install test: 1 passed, 0 failed"
