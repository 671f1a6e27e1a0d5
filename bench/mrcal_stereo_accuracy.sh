#!/usr/bin/env bash
# mrcal 2.2 on exactly our accuracy split and our corners: its joint solve (board warp,
# outlier rejection, LENSMODEL_OPENCV5) on the first 72 pairs as captured, converted to an
# OpenCV stereo YAML, then checked by `flexvi check stereo` on the later pairs, the same
# check as ours. Needs mrcal and python3-mrcal (Debian packages).
#   bash bench/mrcal_stereo_accuracy.sh build ../shared/data
set -euo pipefail
BUILD=$1
SHARED=$2
HERE=$(cd "$(dirname "$0")" && pwd)
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
"$BUILD/bin/stereo_bench" --shared "$SHARED" --accuracy-only --mrcal-corners "$T/corners.vnl" --mrcal-pairs 72 >/dev/null
start=$(date +%s.%N)
(cd "$SHARED/stereo-chessboard-9x7" && /usr/bin/python3 "$HERE/mrcal_calibrate.py" --corners-cache "$T/corners.vnl" \
  --lensmodel LENSMODEL_OPENCV5 --focal 2600 --object-spacing 20 --object-width-n 9 --object-height-n 7 \
  --outdir "$T" 'cam1_*.jpg' 'cam2_*.jpg') >"$T/log" 2>&1
end=$(date +%s.%N)
/usr/bin/python3 - "$T" <<'PY'
import sys, numpy as np, cv2, mrcal
d = sys.argv[1]
m = [mrcal.cameramodel(f"{d}/camera-{i}.cameramodel") for i in (0, 1)]
rt = m[1].extrinsics_rt_fromref()  # camera 0 is the reference: x_right = R x_left + t
fs = cv2.FileStorage(f"{d}/stereo.yaml", cv2.FILE_STORAGE_WRITE)
for k, cam in (("1", m[0]), ("2", m[1])):
    p = cam.intrinsics()[1]
    fs.write("M" + k, np.array([[p[0], 0, p[2]], [0, p[1], p[3]], [0, 0, 1.0]]))
    fs.write("D" + k, np.array(p[4:9]).reshape(1, 5))
fs.write("R", cv2.Rodrigues(rt[:3])[0]); fs.write("T", rt[3:].reshape(3, 1))
w, h = m[0].imagersize(); fs.write("image_width", int(w)); fs.write("image_height", int(h))
fs.release()
PY
# The later pairs, by file number (the bench lists them beside the corners).
check=$("$BUILD/bin/flexvi" check stereo --stereo "$T/stereo.yaml" --pairs "$T/corners.vnl.later-pairs" --pattern chessboard:9x7:20 2>/dev/null)
echo "| mrcal 2.2 joint solve on our corners, first 72 pairs ($(echo "$end - $start" | bc) s) | $check |"
