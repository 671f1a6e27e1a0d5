#!/usr/bin/env bash
# The test suite under AddressSanitizer + UndefinedBehaviorSanitizer, in its own build
# folder (build-sanitize/ unless BUILD is set), so that the Release build is untouched.
#   scripts/sanitize.sh                 # configure, build everything, run every test
#   scripts/sanitize.sh -R core         # extra arguments go to ctest
#   TARGETS="flexvi_core_test flexvi_io_test" scripts/sanitize.sh -R 'Parse|Core'
#                                       # build only these targets (a quicker partial run)
# Any sanitizer report fails the test it occurs in (halt_on_error). Ceres, OpenCV and the
# C++ runtime are Debian's uninstrumented libraries: errors inside them are not found.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build-sanitize}
JOBS=${JOBS:-2}
flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "${launcher[@]}" \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined"
# shellcheck disable=SC2086
cmake --build "$BUILD" -j"$JOBS" ${TARGETS:+--target $TARGETS}
export ASAN_OPTIONS="${ASAN_OPTIONS:-halt_on_error=1:abort_on_error=0:detect_leaks=1:strict_string_checks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
# Sanitized code runs 2-5 times slower: a longer per-test timeout than ctest's default.
ctest --test-dir "$BUILD" --output-on-failure -j"$JOBS" --timeout 3000 "$@"
