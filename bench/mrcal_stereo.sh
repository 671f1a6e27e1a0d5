#!/usr/bin/env bash
# Times mrcal 2.2's joint solve of both cameras on our detections of the first 100 pairs
# (the corners cache from `stereo_bench --mrcal-corners`), LENSMODEL_OPENCV5, with its
# board warp and outlier rejection.
#   bash bench/mrcal_stereo.sh build/bin/stereo_bench ../shared/data
set -euo pipefail
BENCH=$1
SHARED=$2
HERE=$(cd "$(dirname "$0")" && pwd)
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
"$BENCH" --shared "$SHARED" --mrcal-corners "$T/corners.vnl" >/dev/null
start=$(date +%s.%N)
(cd "$SHARED/stereo-chessboard-9x7" && /usr/bin/python3 "$HERE/mrcal_calibrate.py" --corners-cache "$T/corners.vnl" \
  --lensmodel LENSMODEL_OPENCV5 --focal 2600 --object-spacing 20 --object-width-n 9 --object-height-n 7 \
  --outdir "$T" 'cam1_*.jpg' 'cam2_*.jpg') >"$T/log" 2>&1
end=$(date +%s.%N)
echo "| mrcal 2.2 joint solve, 100 pairs | $(echo "$end - $start" | bc) s | RMS per coordinate $(grep -oE '## RMS error: [0-9.]+' "$T/log" | tail -1 | awk '{print $4}') px |"
