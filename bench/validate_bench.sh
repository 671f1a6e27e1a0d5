#!/usr/bin/env bash
# End-to-end time of `flexvi validate camera` with 4 parts and exactly 100 noise-only runs
# (--runs 100 --min-runs 100), detections cached by a first run (the validation, not the
# detector, is timed): 144 rendered images (`flexvi synth camera`, the 1360x1024 example
# camera, 9x7 board) and the 120 real images of camera 1 if ../shared/data is there.
#   bash bench/validate_bench.sh build/bin/flexvi ../shared/data
set -euo pipefail
FLEXVI=$1
DATA=${2:-}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
"$FLEXVI" synth camera --out "$T/synth" --views 144 --seed 1 >/dev/null 2>&1
run() {  # label, images
  "$FLEXVI" detect --images "$2" --pattern chessboard:9x7:20 -o "$T/warm.json" >/dev/null 2>&1  # fill the cache
  local start end ratio
  start=$(date +%s.%N)
  ratio=$("$FLEXVI" validate camera --images "$2" --pattern chessboard:9x7:20 --split 4 --runs 100 --min-runs 100 \
    --seed 1 --json 2>/dev/null | /usr/bin/python3 -c 'import json,sys; j=json.load(sys.stdin); print("%.2f +- %.2f, %d runs" % (j["ratio"], j["ratio_se"], j["runs"]))')
  end=$(date +%s.%N)
  echo "| $1 | $(echo "$end - $start" | bc) s | ratio $ratio |"
}
echo "| images, 4 parts, 100 noise-only runs | wall time | result |"
echo "|---|---|---|"
run "144 rendered (synth camera)" "$T/synth/*.png"
if [ -n "$DATA" ] && [ -d "$DATA/stereo-chessboard-9x7" ]; then
  run "120 real, camera 1" "$DATA/stereo-chessboard-9x7/cam1_*.jpg"
fi
