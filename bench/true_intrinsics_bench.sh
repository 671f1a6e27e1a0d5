#!/usr/bin/env bash
# End-to-end time of 1000 subsets of 12 images from the 120 images of camera 1: ours
# (`flexvi experiment true-intrinsics`, detections cached by a first run) against the
# peers' `opencv_pipeline.py bootstrap` with the same m and n (it detects every time).
#   bash bench/true_intrinsics_bench.sh build/bin/flexvi ../shared
set -euo pipefail
FLEXVI=$1
SHARED=$2
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
IMAGES="$SHARED/data/stereo-chessboard-9x7/cam1_*.jpg"
"$FLEXVI" detect --images "$IMAGES" --pattern chessboard:9x7:20 -o "$T/warm.json" 2>/dev/null  # fill the cache
start=$(date +%s.%N)
"$FLEXVI" experiment true-intrinsics --images "$IMAGES" --pattern chessboard:9x7:20 --out "$T/ours" --runs 1000 --size 12 --seed 1 >/dev/null 2>&1
ours=$(echo "$(date +%s.%N) - $start" | bc)
start=$(date +%s.%N)
/usr/bin/python3 "$SHARED/peers/opencv_pipeline.py" bootstrap --images "$IMAGES" --pattern 9x7 --square 20 \
  --samples 1000 --size 12 --seed 1 >"$T/peer.json"
peer=$(echo "$(date +%s.%N) - $start" | bc)
echo "| 1000 subsets of 12 images, camera 1 | ours $ours s | opencv_pipeline.py bootstrap $peer s | $(echo "scale=1; $peer / $ours" | bc)x |"
