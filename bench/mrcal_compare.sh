#!/usr/bin/env bash
# Times mrcal 2.2 (Debian's mrcal package) on exactly our detections: the corners cache
# written by `calib_bench --mrcal-corners`, the first N images with the target found,
# LENSMODEL_OPENCV5. Prints a Markdown table: wall seconds, for mrcal's default solve
# (board warp + outlier rejection) and with both skipped (closest to OpenCV's objective).
#
#   bash bench/mrcal_compare.sh build/bin/calib_bench ../shared/data
set -euo pipefail
BENCH=$1
SHARED=$2
HERE=$(cd "$(dirname "$0")" && pwd)
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
"$BENCH" --shared "$SHARED" --mrcal-corners "$T/corners.vnl" --real-only 1 >/dev/null
mapfile -t FOUND < <(awk '$2 != "-" && !/^#/ {print $1}' "$T/corners.vnl" | uniq)
echo "| views | mrcal s (warp + outliers) | mrcal RMS | mrcal s (no warp, no outliers) | mrcal RMS |"
echo "|---|---|---|---|---|"
for n in 12 24 48 96; do
  # mrcal takes one glob per camera: give it a cache holding only the first n views.
  printf '%s\n' "${FOUND[@]:0:$n}" >"$T/names"
  awk 'NR == FNR {keep[$1] = 1; next} /^#/ || ($1 in keep)' "$T/names" "$T/corners.vnl" >"$T/corners_$n.vnl"
  row="| $n"
  for extra in "" "--skip-calobject-warp-solve --skip-outlier-rejection"; do
    start=$(date +%s.%N)
    # shellcheck disable=SC2086
    (cd "$SHARED/stereo-chessboard-9x7" && /usr/bin/python3 "$HERE/mrcal_calibrate.py" --corners-cache "$T/corners_$n.vnl" \
      --lensmodel LENSMODEL_OPENCV5 --focal 2600 --object-spacing 20 --object-width-n 9 \
      --object-height-n 7 --outdir "$T" $extra 'cam1_*.jpg') >"$T/log" 2>&1
    end=$(date +%s.%N)
    rms=$(grep -oE '## RMS error: [0-9.]+' "$T/log" | tail -1 | awk '{print $4}')
    row="$row | $(echo "$end - $start" | bc) | ${rms:-?}"
  done
  echo "$row |"
done
