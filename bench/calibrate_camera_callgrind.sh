#!/usr/bin/env bash
# Instructions of the camera calibration (issue 13), free of the machine's load: callgrind
# counts `flexvi::CalibrateCamera*` on the first 96 images of camera 1, one thread, from a
# detection cache filled first (so detection is not counted).
#   bash bench/calibrate_camera_callgrind.sh build/bin/flexvi ../shared
# Prints the total and the largest parts (inclusive). Takes about 20 s (valgrind).
set -euo pipefail
FLEXVI=$1
SHARED=$2
D=$(cd "$SHARED/data/stereo-chessboard-9x7" && pwd)
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
ls "$D"/cam1_*.jpg | sort | head -96 > "$T/cam1_96.txt"
"$FLEXVI" detect --images "$T/cam1_96.txt" --pattern chessboard:9x7:20 --cache "$T/cache" -o "$T/d.json" 2> /dev/null
valgrind --tool=callgrind --callgrind-out-file="$T/cg.out" "--toggle-collect=flexvi::CalibrateCamera*" \
  "$FLEXVI" calibrate camera --images "$T/cam1_96.txt" --pattern chessboard:9x7:20 --cache "$T/cache" \
  -o "$T/c.yaml" --threads 1 > /dev/null 2>&1
callgrind_annotate --inclusive=yes "$T/cg.out" 2> /dev/null |
  grep -E "PROGRAM TOTALS|StandardDeviations\(|SolveByChord|SolveAndRejectCorners|ClosedFormStart|Linearise\(|ViewReprojectionCost::Evaluate" |
  cut -c1-140
