#!/usr/bin/env bash
# Builds flexvi's libFuzzer targets (fuzz/, one per input parser) with Debian's clang 14
# and -fsanitize=fuzzer,address,undefined in build-fuzz/ (separate from build/), then
# runs each for a bounded time. Seeds: fuzz/seeds/<target>/ plus, at run time, the real
# files of ../shared/data (read there, never copied into the project).
#
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]     (default: 60 s, every target)
#   FUZZ_PARALLEL=8 scripts/fuzz.sh 600                  (targets at once; default 1)
#
# Targets: pose_json (and robot poses) pose_csv camera_yaml stereo_yaml pattern pairs_list
# point_csv cache_entry report (a result JSON to its HTML page, figures off). Runs FUZZ_PARALLEL targets at a time (default 1) under nice -n FUZZ_NICE (19);
# each runs SECONDS_PER_TARGET of wall time, so parallel runs on few cores execute less
# each (the executions are printed). Prints one line per
# target (seconds, executions, findings); a finding is saved as
# build-fuzz/findings/<target>-crash-* and makes the script exit 1. Needs clang-14 and
# libclang-rt-14-dev.
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_PER_TARGET=${1:-60}
[ $# -gt 0 ] && shift
ALL="pose_json pose_csv camera_yaml stereo_yaml pattern pairs_list point_csv cache_entry report"
TARGETS=${*:-$ALL}
SHARED=../shared/data
B=build-fuzz
CXX=${CXX_FUZZ:-clang++-14}
command -v "$CXX" >/dev/null || { echo "fuzz.sh: $CXX not found (apt-get install clang-14 libclang-rt-14-dev)" >&2; exit 2; }
LAUNCHER=""
command -v ccache >/dev/null && LAUNCHER="-DCMAKE_CXX_COMPILER_LAUNCHER=ccache"
cmake -S . -B "$B" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="$CXX" $LAUNCHER \
  -DFLEXVI_FUZZ=ON -DFLEXVI_BUILD_TESTS=OFF -DFLEXVI_BUILD_BENCH=OFF \
  -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer" \
  >/dev/null
build_targets=""
for t in $TARGETS; do build_targets="$build_targets fuzz_$t"; done
# shellcheck disable=SC2086
nice -n 10 cmake --build "$B" -j2 --target $build_targets >/dev/null
mkdir -p "$B/findings" "$B/logs"
PARALLEL=${FUZZ_PARALLEL:-1}
run_target() {
  set +e
  local t=$1
  local corpus="$B/corpus/$t"
  local extra="$B/seeds-shared/$t"
  mkdir -p "$corpus" "$extra"
  # Seeds from the real data, referenced (or derived) at run time.
  case $t in
    pose_json)
      [ -d "$SHARED/handeye" ] && ln -sf "$(realpath "$SHARED"/handeye/*.json)" "$extra/" ;;
    pairs_list)
      if [ -d "$SHARED/stereo-chessboard-9x7" ]; then
        for f in "$SHARED"/stereo-chessboard-9x7/cam1_0[0-4]*.jpg; do echo "$f,${f/cam1_/cam2_}"; done >"$extra/real_pairs.txt"
      fi ;;
  esac
  local log="$B/logs/$t.log"
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 ASAN_OPTIONS=detect_leaks=1 \
    nice -n "${FUZZ_NICE:-19}" "$B/fuzz/fuzz_$t" -max_total_time="$SECONDS_PER_TARGET" -max_len=16384 -timeout=10 \
    -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$B/findings/$t-" \
    "$corpus" "fuzz/seeds/$t" "$extra" >"$log" 2>&1
  echo $? >"$B/logs/$t.rc"
}
running=0
for t in $TARGETS; do
  run_target "$t" &
  running=$((running + 1))
  if [ "$running" -ge "$PARALLEL" ]; then
    wait -n || true
    running=$((running - 1))
  fi
done
wait || true
status=0
for t in $TARGETS; do
  log="$B/logs/$t.log"
  rc=$(cat "$B/logs/$t.rc" 2>/dev/null || echo "?")
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  secs=$(grep -o 'Done [0-9]* runs in [0-9]* second' "$log" | grep -o 'in [0-9]*' | grep -o '[0-9]*' || echo "?")
  findings=$( (ls "$B/findings/$t-"* 2>/dev/null || true) | wc -l)
  echo "fuzz_$t: ${secs:-?} s, ${execs:-?} executions, $findings findings (exit $rc, log $log)"
  { [ "$rc" != "0" ] || [ "$findings" -ne 0 ]; } && status=1
done
exit $status
