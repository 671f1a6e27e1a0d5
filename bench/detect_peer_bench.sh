#!/usr/bin/env bash
# Detection end to end, side by side with the peer (issue 13): the first 96 images of
# camera 1 (sorted by name, as the peer takes them), no detection cache on our side.
#   bash bench/detect_peer_bench.sh build/bin/flexvi ../shared [runs]
#   ROWS="1 3" bash bench/detect_peer_bench.sh ...   # only those rows (numbered from 1)
# Prints wall and CPU (user + system) seconds (the run of median wall time of `runs`,
# default 3) and the peer / ours ratios; the peer is run as often. On a loaded machine the
# wall times mislead (ours runs 2 threads, the peer 1): compare the CPU columns too. `nproc`, the load average and the commands are printed with the numbers.
set -euo pipefail
FLEXVI=$1
SHARED=$2
RUNS=${3:-3}
PEER="/usr/bin/python3 $SHARED/peers/opencv_pipeline.py"
D=$(cd "$SHARED/data/stereo-chessboard-9x7" && pwd)
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
ls "$D"/cam1_*.jpg | sort | head -96 > "$T/cam1_96.txt"
wall() {  # "wall cpu" seconds of one command (its output discarded; cpu = user + system)
  /usr/bin/time -f "%e %U %S" -o "$T/time" "$@" > /dev/null 2> "$T/stderr" ||
    { echo "failed: $*" >&2; cat "$T/stderr" >&2; exit 1; }
  awk '{printf "%s %.2f\n", $1, $2 + $3}' "$T/time"
}
median() { sort -g | awk '{a[NR] = $0} END {print a[int((NR + 1) / 2)]}'; }  # by wall time
ROWS=${ROWS:-1 2 3 4 5}
ROW=0
row() {  # label, ours command..., --, peer command...
  ROW=$((ROW + 1))
  case " $ROWS " in *" $ROW "*) ;; *) return 0 ;; esac
  local label=$1; shift
  local ours=() peer=()
  while [ "$1" != "--" ]; do ours+=("$1"); shift; done
  shift
  peer=("$@")
  local o p
  o=$(for _ in $(seq "$RUNS"); do wall "${ours[@]}"; done | median)
  p=$(for _ in $(seq "$RUNS"); do wall "${peer[@]}"; done | median)
  set -- $o $p
  echo "| $label | $1 | $2 | $3 | $4 | $(echo "scale=1; $3 / $1" | bc)x | $(echo "scale=1; $4 / $2" | bc)x |"
}
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), load average $(cut -d' ' -f1-3 /proc/loadavg)"
echo "| 96 images of camera 1, no cache | ours wall s | ours cpu s | peer wall s | peer cpu s | wall ratio | cpu ratio |"
echo "|---|---|---|---|---|---|---|"
row "detect (ours: default refinement)" "$FLEXVI" detect --images "$T/cam1_96.txt" --pattern chessboard:9x7:20 --no-cache -o "$T/d.json" -- \
  $PEER detect --images "$D/cam1_*.jpg" --pattern 9x7 --first 96
row "detect, ours --opencv-corners" "$FLEXVI" detect --images "$T/cam1_96.txt" --pattern chessboard:9x7:20 --no-cache --opencv-corners -o "$T/d.json" -- \
  $PEER detect --images "$D/cam1_*.jpg" --pattern 9x7 --first 96
row "calibrate camera (ours: default model, bootstrap std devs)" "$FLEXVI" calibrate camera --images "$T/cam1_96.txt" --pattern chessboard:9x7:20 --no-cache -o "$T/c.yaml" -- \
  $PEER calibrate --images "$D/cam1_*.jpg" --pattern 9x7 --square 20 --first 96
row "calibrate camera, ours --opencv-compatible" "$FLEXVI" calibrate camera --images "$T/cam1_96.txt" --pattern chessboard:9x7:20 --no-cache --opencv-compatible -o "$T/c.yaml" -- \
  $PEER calibrate --images "$D/cam1_*.jpg" --pattern 9x7 --square 20 --first 96
RUNS=1 row "true-intrinsics 1000 x 12 of all 120 images (detection included)" "$FLEXVI" experiment true-intrinsics --images "$D/cam1_*.jpg" --pattern chessboard:9x7:20 --no-cache --out "$T/ti" --runs 1000 --size 12 --seed 1 -- \
  $PEER bootstrap --images "$D/cam1_*.jpg" --pattern 9x7 --square 20 --samples 1000 --size 12 --seed 1
