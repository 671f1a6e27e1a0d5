#!/usr/bin/env bash
# End-to-end checks of hostile input (issue 10, the input side): every case gives one
# 'flexvi: error:' line, exit code 2 and no output file, or (where stated) a result that
# holds the right numbers. usage: cli_input_test.sh FLEXVI [SHARED_DATA]
set -u
FLEXVI=$1
SHARED=${2:-}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
source "$(dirname "$0")/cli_lib.sh"


# A small synthetic set, a camera file and hand-eye poses to mutate.
"$FLEXVI" synth camera --out "$T/set" --views 5 --seed 4 >/dev/null 2>&1 || bad "synth camera"
CAM="$T/set/true_camera.yaml"
"$FLEXVI" synth handeye -o "$T/he.json" --seed 3 >/dev/null 2>&1 || bad "synth handeye"

# --- Only regular files, bounded before reading (issue 24) --------------------------------
# A FIFO would block the reader for good, /dev/zero never ends, a sparse 3 GiB camera file
# would be read whole: each is refused at once, by what it is or by its size (fstat).
mkfifo "$T/fifo.json" "$T/fifo.yaml" "$T/fifo.csv" "$T/fifo.txt"
truncate -s 3G "$T/huge.yaml"
expect_error "a FIFO as --poses" "$T/h.yaml" "is a FIFO, not a regular file" timeout 20 "$FLEXVI" calibrate handeye --poses "$T/fifo.json" -o "$T/h.yaml"
expect_error "a FIFO as --camera" "$T/uf" "is a FIFO, not a regular file" timeout 20 "$FLEXVI" undistort --camera "$T/fifo.yaml" --images "$T/set/img_000.png" --out-dir "$T/uf"
expect_error "a FIFO as --points" "" "is a FIFO, not a regular file" timeout 20 "$FLEXVI" triangulate --pattern chessboard:9x7:20 --stereo "$T/fifo.yaml" --points "$T/fifo.csv"
expect_error "a FIFO as an image list" "$T/cf.yaml" "is a FIFO" timeout 20 "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/fifo.txt" -o "$T/cf.yaml"
expect_error "a FIFO as a report's input" "$T/rf.html" "is a FIFO, not a regular file" timeout 20 "$FLEXVI" report "$T/fifo.json" -o "$T/rf.html"
expect_error "/dev/zero as --poses" "$T/h.yaml" "is a character device, not a regular file" timeout 20 "$FLEXVI" calibrate handeye --poses /dev/zero -o "$T/h.yaml"
expect_error "/dev/zero as --camera" "$T/uz" "is a character device" timeout 20 "$FLEXVI" undistort --camera /dev/zero --images "$T/set/img_000.png" --out-dir "$T/uz"
expect_error "a sparse 3 GiB camera file" "$T/uh" "holds 3.0 GiB, more than the 1.0 MiB allowed" timeout 20 "$FLEXVI" undistort --camera "$T/huge.yaml" --images "$T/set/img_000.png" --out-dir "$T/uh"
expect_error "a sparse 3 GiB pose file" "$T/h.yaml" "more than the 64.0 MiB allowed for a pose file" timeout 20 "$FLEXVI" calibrate handeye --poses "$T/huge.yaml" -o "$T/h.yaml"
expect_error "a sparse 3 GiB result for report" "$T/rh.html" "more than the 64.0 MiB allowed for a result JSON" timeout 20 "$FLEXVI" report "$T/huge.yaml" -o "$T/rh.html"
cp "$T/set/img_000.png" "$T/fifo_set_a.png"
mkfifo "$T/fifo_set_b.png"
expect_error "a FIFO in an image glob" "$T/cg.yaml" "is a FIFO" timeout 20 "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/fifo_set_b.png" -o "$T/cg.yaml"

# --- Crashes ---------------------------------------------------------------------------
expect_error "27,000-character --pattern" "$T/c1.yaml" "is too long" \
  "$FLEXVI" calibrate camera --images "$T/set/*.png" --pattern "chessboard:9x7:$(printf '1%.0s' $(seq 27000))" -o "$T/c1.yaml"
python3 -c "import sys; open(sys.argv[1],'w').write('%YAML:1.0\n---\na: ' + '[' * 40000)" "$T/deep.yaml"
python3 -c "import sys; open(sys.argv[1],'w').write('%YAML:1.0\n---\na:\n' + '- ' * 40000 + '1\n')" "$T/deep2.yaml"
expect_error "YAML nested 40,000 deep (--camera)" "$T/u1" "nests deeper than 64 levels" "$FLEXVI" undistort --camera "$T/deep.yaml" --images "$T/set/img_000.png" --out-dir "$T/u1"
expect_error "YAML nested 40,000 deep (--stereo)" "" "nests deeper than 64 levels" "$FLEXVI" triangulate --pattern chessboard:9x7:20 --stereo "$T/deep2.yaml" --points "$T/none.csv"
# A cache entry marked found with no points is detected again, and --draw works.
"$FLEXVI" detect --pattern chessboard:9x7:20 --images "$T/set/img_00[01].png" --cache "$T/cache" -o "$T/d0.json" 2>/dev/null || bad "detect (fill the cache)"
for f in "$T"/cache/*.json; do echo '{"file":"x","width":1360,"height":1024,"found":true,"points":[]}' >"$f"; done
"$FLEXVI" detect --pattern chessboard:9x7:20 --images "$T/set/img_00[01].png" --cache "$T/cache" -o "$T/d1.json" --draw "$T/drawn" 2>/dev/null \
  && python3 - "$T/d1.json" <<'PY' && ok || bad "a found-without-points cache entry is detected again"
import json, sys
d = json.load(open(sys.argv[1]))
assert all(im["found"] and len(im["points"]) == 63 for im in d["images"]), d
PY

# --- Exit code 2, not 1 ------------------------------------------------------------------
mutate() {  # mutate OUT PYTHON-STATEMENT: the synthetic pose file changed by the statement (d is the JSON)
  python3 -c "import json,sys; d=json.load(open(sys.argv[1])); $2; json.dump(d,open(sys.argv[3],'w'))" "$T/he.json" - "$1"
}
mutate "$T/p1.json" "d['units']=5"
expect_error "units not a string" "$T/h.yaml" "\"units\" is not a string" "$FLEXVI" calibrate handeye --poses "$T/p1.json" -o "$T/h.yaml"
echo '[1, 2, 3]' >"$T/p2.json"
expect_error "top level not an object" "$T/h.yaml" "is not a JSON object" "$FLEXVI" calibrate handeye --poses "$T/p2.json" -o "$T/h.yaml"
mutate "$T/p3.json" "d['poses'][0]['T_base_flange']={'translation':[1,2,3,4],'quaternion_xyzw':[0,0,0,1]}"
expect_error "translation of length 4" "$T/h.yaml" "translation must be an array of 3 numbers" "$FLEXVI" calibrate handeye --poses "$T/p3.json" -o "$T/h.yaml"
mutate "$T/p4.json" "d['poses'][0]['T_base_flange']={'translation':[1,2,3],'quaternion_xyzw':'0,0,0,1'}"
expect_error "quaternion a string" "$T/h.yaml" "quaternion_xyzw must be an array of 4 numbers" "$FLEXVI" calibrate handeye --poses "$T/p4.json" -o "$T/h.yaml"
expect_error "columns 2147483648" "$T/c2.yaml" "at most 1000 points along a side" "$FLEXVI" calibrate camera --images "$T/set/*.png" --pattern chessboard:2147483648x2:20 -o "$T/c2.yaml"
expect_error "400-digit spacing" "$T/c3.yaml" "is too long" "$FLEXVI" calibrate camera --images "$T/set/*.png" --pattern "chessboard:9x7:$(printf '9%.0s' $(seq 400))" -o "$T/c3.yaml"
mkdir -p "$T/loop" && cp "$T"/set/img_00[0-4].png "$T/loop/" && ln -s "$T/loop/x.png" "$T/loop/x.png"
expect_error "symbolic link loop in an image folder" "$T/c4.yaml" "Too many levels of symbolic links" "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/loop" -o "$T/c4.yaml" --no-cache
mkdir -p "$T/latin1" && cp "$T"/set/img_00[0-3].png "$T/latin1/" && cp "$T/set/img_004.png" "$T/latin1/bild_$(printf '\xe4').png"
expect_error "file name not UTF-8 (before any output)" "$T/c5.yaml" "is not valid UTF-8" "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/latin1" -o "$T/c5.yaml" --json --no-cache
# Memory exhaustion: a clear line, exit 2 (an address-space limit makes allocations fail).
(ulimit -v 600000 2>/dev/null && "$FLEXVI" synth handeye -o "$T/big.json" --poses 100000 >/dev/null 2>&1
 "$FLEXVI" calibrate handeye --poses "$T/big.json" -o "$T/big.yaml" >"$T/stdout" 2>"$T/stderr"; echo $? >"$T/rc")
if [ -s "$T/big.json" ] && [ "$(cat "$T/rc")" != 0 ]; then
  [ "$(cat "$T/rc")" = 2 ] && grep -q '^flexvi: error: ' "$T/stderr" && [ ! -e "$T/big.yaml" ] && ok \
    || bad "memory exhaustion: exit $(cat "$T/rc"), $(head -c 300 "$T/stderr")"
fi

# --- NaN and inf -------------------------------------------------------------------------
mutate "$T/n1.json" "d['poses'][2]['T_base_flange'][0][3]=1e200"
expect_error "translation 1e200" "$T/h.yaml" "a translation over 1e9" "$FLEXVI" calibrate handeye --poses "$T/n1.json" -o "$T/h.yaml"
awk 'BEGIN{d=0} /distortion_coefficients/{d=1} d&&/data:/{sub(/\[ *[^,]*,/,"[ .nan,"); d=0} {print}' "$CAM" >"$T/nan_cam.yaml"
grep -q '\.nan' "$T/nan_cam.yaml" || bad "test setup: no NaN in the camera file"
expect_error "NaN distortion coefficient" "$T/u2" "distortion_coefficients holds NaN or infinity" "$FLEXVI" undistort --camera "$T/nan_cam.yaml" --images "$T/set/img_000.png" --out-dir "$T/u2"
awk 'BEGIN{d=0} /distortion_coefficients/{d=1} d&&/data:/{sub(/\[ *[^,]*,/,"[ .inf,"); d=0} {print}' "$CAM" >"$T/inf_cam.yaml"
expect_error "inf distortion coefficient" "$T/u3" "distortion_coefficients holds NaN or infinity" "$FLEXVI" undistort --camera "$T/inf_cam.yaml" --images "$T/set/img_000.png" --out-dir "$T/u3"
stereo_file() {  # stereo_file OUT T-DATA: a stereo file of two copies of the synthetic camera
  python3 - "$CAM" "$1" "$2" <<'PY'
import re, sys
cam = open(sys.argv[1]).read()
def block(key):
    m = re.search(key + r": !!opencv-matrix.*?data: \[[^\]]*\]", cam, re.S)
    return m.group(0)
k, d = block("camera_matrix"), block("distortion_coefficients")
w = re.search(r"image_width: (\d+)", cam).group(1); h = re.search(r"image_height: (\d+)", cam).group(1)
out = "%YAML:1.0\n---\nimage_width: " + w + "\nimage_height: " + h + "\n"
for i in ("1", "2"):
    out += k.replace("camera_matrix", "M" + i) + "\n" + d.replace("distortion_coefficients", "D" + i) + "\n"
out += "R: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]\n"
out += "T: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ " + sys.argv[3] + " ]\nunit: mm\n"
open(sys.argv[2], "w").write(out)
PY
}
stereo_file "$T/rig.yaml" "-250., 0., 0."
stereo_file "$T/rig_t0.yaml" "0., 0., 0."
printf '700,500,650,500\n' >"$T/pts.csv"
expect_error "T = 0 in a stereo file" "" "T (the baseline) is zero" "$FLEXVI" triangulate --pattern chessboard:9x7:20 --stereo "$T/rig_t0.yaml" --points "$T/pts.csv"
expect_error "--alpha nan" "$T/u4" "--alpha: must be a finite number" "$FLEXVI" undistort --camera "$CAM" --images "$T/set/img_000.png" --out-dir "$T/u4" --alpha nan
expect_error "--alpha nan (rectify)" "$T/r1" "--alpha: must be a finite number" "$FLEXVI" rectify --stereo "$T/rig.yaml" --left "$T/set/img_000.png" --right "$T/set/img_001.png" --out-dir "$T/r1" --alpha nan
expect_error "--blur nan" "$T/s1" "--blur: must be a finite number" "$FLEXVI" synth camera --out "$T/s1" --views 3 --blur nan
expect_error "--distance inf" "$T/s2.json" "--distance: must be a finite number" "$FLEXVI" synth handeye -o "$T/s2.json" --distance inf

# --- Bad input accepted silently -------------------------------------------------------
mutate "$T/b1.json" "d['poses'][3]=[1,2]"
expect_error "pose entry not an object" "$T/h.yaml" "pose 3 is not an object" "$FLEXVI" calibrate handeye --poses "$T/b1.json" -o "$T/h.yaml"
mutate "$T/b2.json" "d['poses'][2].pop('T_object_camera'); d['poses'][5].pop('T_base_flange')"
expect_error "missing camera pose in one entry, robot pose in another" "$T/h.yaml" "pose 2 has no camera pose" "$FLEXVI" calibrate handeye --poses "$T/b2.json" -o "$T/h.yaml"
grep -q "pose 2" "$T/stderr" && ok || bad "the entry missing a pose is named: $(cat "$T/stderr")"
mutate "$T/b3.json" "d['poses'][1]['T_base_flange'][0].append(7)"
expect_error "extra array element" "$T/h.yaml" "must hold 4 numbers" "$FLEXVI" calibrate handeye --poses "$T/b3.json" -o "$T/h.yaml"
mutate "$T/b4.json" "d['poses'][0]['T_base_flange']={'translation':[1,2,3],'quaternion_xyzw':[0,0,0,1],'quaternion_wxyz':[1,0,0,0]}"
expect_error "both quaternion keys" "$T/h.yaml" "both quaternion_xyzw and quaternion_wxyz are given" "$FLEXVI" calibrate handeye --poses "$T/b4.json" -o "$T/h.yaml"
python3 - "$T/he.json" "$T/poses.csv" <<'PY'
import json, sys, math
d = json.load(open(sys.argv[1]))
def quat(m):  # xyzw of a rotation matrix
    t = m[0][0] + m[1][1] + m[2][2]
    w = math.sqrt(max(0, 1 + t)) / 2
    x = math.copysign(math.sqrt(max(0, 1 + m[0][0] - m[1][1] - m[2][2])) / 2, m[2][1] - m[1][2])
    y = math.copysign(math.sqrt(max(0, 1 - m[0][0] + m[1][1] - m[2][2])) / 2, m[0][2] - m[2][0])
    z = math.copysign(math.sqrt(max(0, 1 - m[0][0] - m[1][1] + m[2][2])) / 2, m[1][0] - m[0][1])
    return [x, y, z, w]
cols = [n + "." + c for n in ("T_base_flange", "T_object_camera") for c in ("tx", "ty", "tz", "qx", "qy", "qz", "qw")]
rows = [",".join(cols)]
for p in d["poses"]:
    v = []
    for n in ("T_base_flange", "T_object_camera"):
        m = p[n]
        v += [m[0][3], m[1][3], m[2][3]] + quat(m)
    rows.append(",".join(repr(x) for x in v))
open(sys.argv[2], "w").write("\n".join(rows) + "\n")
PY
"$FLEXVI" calibrate handeye --poses "$T/poses.csv" -o "$T/hcsv.yaml" >/dev/null 2>&1 && ok || bad "the CSV form of the synthetic poses is read"
sed '3s/^\([-0-9.e]*\),/\1abc,/' "$T/poses.csv" >"$T/poses_abc.csv"
grep -q 'abc' "$T/poses_abc.csv" || bad "test setup: no 1abc cell"
expect_error "CSV number read by prefix (1abc)" "$T/h.yaml" "is not a finite number" "$FLEXVI" calibrate handeye --poses "$T/poses_abc.csv" -o "$T/h.yaml"
sed 's/0\., 0\., 1\. \]/0., 0., 2. ]/' "$CAM" >"$T/k22.yaml"
grep -q '2\. \]' "$T/k22.yaml" || bad "test setup: K[2][2] unchanged"
expect_error "camera YAML with K[2][2] = 2" "$T/u5" "its last row must be 0 0 1" "$FLEXVI" undistort --camera "$T/k22.yaml" --images "$T/set/img_000.png" --out-dir "$T/u5"
python3 - "$CAM" "$T/d15.yaml" <<'PY'
import re, sys
cam = open(sys.argv[1]).read()
cam = re.sub(r"(distortion_coefficients: !!opencv-matrix\s*rows: )\d+(.*?data: \[)[^\]]*\]",
             lambda m: m.group(1) + "15" + m.group(2) + " " + ", ".join(["0."] * 15) + " ]", cam, flags=re.S)
open(sys.argv[2], "w").write(cam)
PY
expect_error "camera YAML with 15 coefficients" "$T/u6" "has 15 coefficients" "$FLEXVI" undistort --camera "$T/d15.yaml" --images "$T/set/img_000.png" --out-dir "$T/u6"
sed 's/image_width: [0-9]*/image_width: 1000/' "$CAM" >"$T/cam1000.yaml"
"$FLEXVI" synth camera --out "$T/set_b" --views 3 --seed 5 >/dev/null 2>&1 || bad "synth camera (a second set)"
for i in 0 1 2; do echo "$T/set/img_00$i.png,$T/set_b/img_00$i.png"; done >"$T/size_pairs.txt"
expect_error "--fix-intrinsics with a camera file of another image size" "$T/s3.yaml" "is for 1000x1024 images but the images are 1360x1024" "$FLEXVI" calibrate stereo --pattern chessboard:9x7:20 \
  --pairs "$T/size_pairs.txt" --fix-intrinsics --left-camera "$T/cam1000.yaml" \
  --right-camera "$T/cam1000.yaml" -o "$T/s3.yaml" --cache "$T/cache"
mkdir -p "$T/copy" && for i in 0 1 2 3 4; do cp "$T/set/img_00$i.png" "$T/copy/right_00$i.png"; done
expect_error "left = right (copies)" "$T/s4.yaml" "hold the same image" "$FLEXVI" calibrate stereo --pattern chessboard:9x7:20 --left "$T/set/img_00[0-4].png" --right "$T/copy/*.png" -o "$T/s4.yaml" --cache "$T/cache"
expect_error "left = right (one set twice)" "$T/s5.yaml" "is one file twice" "$FLEXVI" calibrate stereo --pattern chessboard:9x7:20 --left "$T/set/img_00[0-4].png" --right "$T/set/img_00[0-4].png" -o "$T/s5.yaml" --cache "$T/cache"
printf 'xl,yl,xr,yr\n700 500 650 500\n' >"$T/pts_blank.csv"
"$FLEXVI" triangulate --pattern chessboard:9x7:20 --stereo "$T/rig.yaml" --points "$T/pts_blank.csv" >"$T/tri_blank.txt" 2>/dev/null
"$FLEXVI" triangulate --pattern chessboard:9x7:20 --stereo "$T/rig.yaml" --points "$T/pts.csv" >"$T/tri_comma.txt" 2>/dev/null
[ -s "$T/tri_comma.txt" ] && cmp -s "$T/tri_blank.txt" "$T/tri_comma.txt" && ok || bad "triangulate reads '700 500 650 500' as (700, 500, 650, 500)"
printf '700,500,650\n' >"$T/pts3.csv"
expect_error "triangulate: three numbers" "" "has 3 fields" "$FLEXVI" triangulate --pattern chessboard:9x7:20 --stereo "$T/rig.yaml" --points "$T/pts3.csv"
mkdir -p "$T/trunc" && cp "$T"/set/img_00[0-3].png "$T/trunc/"
python3 -c "
import cv2, sys
img = cv2.imread(sys.argv[1], cv2.IMREAD_GRAYSCALE)
ok, buf = cv2.imencode('.jpg', img)
open(sys.argv[2], 'wb').write(buf.tobytes()[: len(buf) // 2])" "$T/set/img_004.png" "$T/trunc/img_004.jpg" 2>/dev/null \
  || head -c 20000 "$SHARED/stereo-chessboard-9x7/cam1_014.jpg" >"$T/trunc/img_004.jpg" 2>/dev/null
if [ -s "$T/trunc/img_004.jpg" ]; then
  expect_error "truncated JPEG" "$T/c6.yaml" "is a truncated JPEG" "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/trunc" -o "$T/c6.yaml" --no-cache
  grep -q "img_004.jpg" "$T/stderr" && ok || bad "the truncated JPEG is named"
fi

# --- Clear messages ------------------------------------------------------------------------
"$FLEXVI" calibrate handeye --poses "$T/he.json" -o "$T/ok.yaml" >/dev/null 2>"$T/stderr" || bad "calibrate handeye"
grep -qE '^[IWE][0-9]{4} ' "$T/stderr" && bad "glog lines on stderr: $(head -2 "$T/stderr")" || ok
printf '%%YAML:1.0\n---\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: [\n' >"$T/broken.yaml"
expect_error "broken YAML: no raw OpenCV text" "$T/u7" "cannot parse" "$FLEXVI" undistort --camera "$T/broken.yaml" --images "$T/set/img_000.png" --out-dir "$T/u7"
printf '{"units": "mm", "poses": [tru' >"$T/broken.json"
expect_error "broken JSON: no nlohmann error code" "$T/h.yaml" "is not valid JSON" "$FLEXVI" calibrate handeye --poses "$T/broken.json" -o "$T/h.yaml"
head -c 130000 /dev/zero | tr '\0' 'x' >"$T/big_units"
mutate "$T/m1.json" "d['units']=open('$T/big_units').read()"
expect_error "130 KB of input is not echoed back" "$T/h.yaml" "is not a unit name" "$FLEXVI" calibrate handeye --poses "$T/m1.json" -o "$T/h.yaml"
: >"$T/empty_pairs.txt"
expect_error "empty pairs file" "$T/s6.yaml" "names no pairs" "$FLEXVI" calibrate stereo --pattern chessboard:9x7:20 --pairs "$T/empty_pairs.txt" -o "$T/s6.yaml"
grep -q "names no pairs" "$T/stderr" && ok || bad "empty pairs file message: $(cat "$T/stderr")"

# --- Interrupted runs ---------------------------------------------------------------------
# SIGINT or SIGTERM during a run with several outputs: exit 128 + signal, the old outputs
# untouched, no hidden temporaries left; a SIGKILLed run's temporaries are removed by the
# next run writing the same outputs.
mkdir -p "$T/intr"
for sig in INT TERM; do
  echo "old" >"$T/intr/cam.yaml"
  "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/set/*.png" --cache "$T/cache" \
    -o "$T/intr/cam.yaml" --ros "$T/intr/ros.yaml" --bootstrap-samples 100000 >/dev/null 2>"$T/intr.err" &
  pid=$!
  sleep 1.5
  kill -s "$sig" "$pid"
  wait "$pid"
  rc=$?
  want=$((128 + $(kill -l "$sig")))
  [ "$rc" -eq "$want" ] && [ "$(cat "$T/intr/cam.yaml")" = "old" ] && [ ! -e "$T/intr/ros.yaml" ] \
    && [ -z "$(ls -A "$T/intr" | grep -v '^cam.yaml$')" ] && ok \
    || bad "SIG$sig during calibrate camera: exit $rc (want $want), folder: $(ls -A "$T/intr" | tr '\n' ' ')"
done
"$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/set/*.png" --cache "$T/cache" \
  -o "$T/intr/cam.yaml" --bootstrap-samples 100000 >/dev/null 2>&1 &
pid=$!
sleep 1.5
kill -9 "$pid"
wait "$pid" 2>/dev/null
"$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/set/*.png" --cache "$T/cache" -o "$T/intr/cam.yaml" \
  --bootstrap-samples 20 >/dev/null 2>&1 && [ "$(ls -A "$T/intr")" = "cam.yaml" ] && ok \
  || bad "temporaries of a SIGKILLed run are not removed by the next run: $(ls -A "$T/intr" | tr '\n' ' ')"

# --- Issue 23: what a new user typed ----------------------------------------------------
# An unquoted glob: the shell gives flexvi many files where one argument was expected.
expect_error "unquoted glob" "$T/g.yaml" "the shell expanded an unquoted glob; quote it" "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images $T/set/img_00*.png -o "$T/g.yaml"
expect_error "extra arguments that are not files" "$T/g.yaml" "not expected" "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/set/*.png" -o "$T/g.yaml" stray words
# `flexvi report` of a calibration YAML: what it reads instead, no parser text.
printf '%%YAML:1.0\n---\nimage_width: 10\n' >"$T/cam_for_report.yaml"
expect_error "report of a YAML file" "$T/r.html" "is a YAML file: flexvi report reads a result JSON" "$FLEXVI" report "$T/cam_for_report.yaml" -o "$T/r.html"
expect_error "report of a YAML file says how to get a result" "$T/r.html" "summary.json" "$FLEXVI" report "$T/cam_for_report.yaml" -o "$T/r.html"
printf '[1, 2]\n' >"$T/array.json"
expect_error "report of a JSON array" "$T/r.html" "is not a JSON object" "$FLEXVI" report "$T/array.json" -o "$T/r.html"
# triangulate: --pattern only with images; points or images, not both nor neither.
printf 'xl,yl,xr,yr\n700,500,650,500\n' >"$T/px.csv"
expect_error "triangulate images without --pattern" "" "requires --pattern" "$FLEXVI" triangulate --stereo "$T/none.yaml" --left "$T/set/img_000.png" --right "$T/set/img_001.png"
expect_error "triangulate without points or images" "" "give --points FILE" "$FLEXVI" triangulate --stereo "$T/none.yaml"
expect_error "triangulate with points and images" "" "not both" "$FLEXVI" triangulate --stereo "$T/none.yaml" --points "$T/px.csv" --left "$T/set/img_000.png" --right "$T/set/img_001.png" --pattern chessboard:9x7:20
expect_error "triangulate --points reads the stereo file, no --pattern" "" "none.yaml" "$FLEXVI" triangulate --stereo "$T/none.yaml" --points "$T/px.csv"
# --- report on hostile results (issue 24 part 3): one line naming the field ------------
SEEDS="$(dirname "$0")/../../fuzz/seeds/report"
python3 - "$SEEDS" "$T" <<'PY'
import json, sys
seeds, t = sys.argv[1], sys.argv[2]
def load(name): return json.load(open(f"{seeds}/{name}.json"))
def save(name, j): json.dump(j, open(f"{t}/{name}.json", "w"))
j = load("camera"); j["views_used"][0]["corners"][0] = []; save("r_corner", j)
j = load("stereo"); j["std_dev"]["rig"]["rotation_vector_deg"] = []; save("r_rig", j)
j = load("stereo_repeatability"); j["F_variance"]["plain"] = []; save("r_fvar", j)
j = load("compare_camera"); j["map"][0] = []; save("r_map", j)
j = load("handeye"); j["movement_axes"][0] = [1.0]; save("r_axes", j)
j = load("camera"); j["report_kind"] = "camera\nflexvi: all fine"; save("r_kind", j)
open(f"{t}/r_nan.json", "w").write('{"report_kind": "camera", "rms": NaN}')
PY
expect_error "report: a short corner" "$T/r.html" "'$T/r_corner.json': views_used[0].corners[0] must be 4 numbers" "$FLEXVI" report "$T/r_corner.json" -o "$T/r.html"
expect_error "report: a short rig std dev" "$T/r.html" "std_dev.rig.rotation_vector_deg must hold 3 elements" "$FLEXVI" report "$T/r_rig.json" -o "$T/r.html"
expect_error "report: a short F variance" "$T/r.html" "F_variance.plain must be 9 numbers" "$FLEXVI" report "$T/r_fvar.json" -o "$T/r.html"
expect_error "report: a short map cell" "$T/r.html" "map[0] must be 3 numbers" "$FLEXVI" report "$T/r_map.json" -o "$T/r.html"
expect_error "report: a short movement axis" "$T/r.html" "movement_axes[0] must be 3 numbers" "$FLEXVI" report "$T/r_axes.json" -o "$T/r.html"
expect_error "report: a report_kind with a newline" "$T/r.html" "is not one flexvi knows" "$FLEXVI" report "$T/r_kind.json" -o "$T/r.html"
expect_error "report: NaN in the JSON text" "$T/r.html" "is not JSON" "$FLEXVI" report "$T/r_nan.json" -o "$T/r.html"
# SIGTERM while gnuplot runs (a stand-in that waits) removes the plot folder (before: a
# 494 MB /tmp/flexvi-plot-* was left).
mkdir -p "$T/fakebin" "$T/tmp"
printf '#!/bin/sh\necho $$ >"%s/fake-gnuplot.pid"\nexec sleep 30\n' "$T" >"$T/fakebin/gnuplot"
chmod +x "$T/fakebin/gnuplot"
PATH="$T/fakebin:$PATH" TMPDIR="$T/tmp" "$FLEXVI" report "$SEEDS/camera.json" -o "$T/r_int.html" 2>"$T/r_int.err" &
rpid=$!
for _ in $(seq 200); do [ -s "$T/fake-gnuplot.pid" ] && break; sleep 0.05; done
left_during=$(ls "$T/tmp" | grep -c '^flexvi-plot-')
kill -TERM "$rpid"
wait "$rpid"
rrc=$?
kill "$(cat "$T/fake-gnuplot.pid" 2>/dev/null)" 2>/dev/null
if [ "$left_during" -ne 1 ]; then bad "report interrupted: $left_during plot folders while gnuplot ran, want 1"
elif [ "$rrc" -ne 143 ]; then bad "report interrupted: exit $rrc, want 143"
elif ls "$T/tmp" | grep -q '^flexvi-plot-'; then bad "report interrupted: the plot folder was left: $(ls "$T/tmp")"
elif [ -e "$T/r_int.html" ]; then bad "report interrupted: wrote the page"
else ok; fi

# --- Real data: stereo pairs shifted by one number --------------------------------------
if [ -n "$SHARED" ] && [ -d "$SHARED/stereo-chessboard-9x7" ]; then
  D="$SHARED/stereo-chessboard-9x7"
  ls "$D"/cam1_0[0-3]*.jpg | head -30 >"$T/left.lst"
  : >"$T/shift.txt"
  prev=""
  for f in $(cat "$T/left.lst"); do
    [ -n "$prev" ] && echo "$prev,${f/cam1_/cam2_}" >>"$T/shift.txt"
    prev=$f
  done
  expect_error "stereo pairs shifted by one number" "$T/s7.yaml" "pairs agree on where the right camera is" "$FLEXVI" calibrate stereo --pattern chessboard:9x7:20 --pairs "$T/shift.txt" -o "$T/s7.yaml" --cache "$T/cache"
else
  echo "SKIP: ../shared/data not found; the shifted-pairs check is skipped"
fi

# flexvi validate camera (docs/validation.md): too few views a part, bad --split, runs.
expect_error "validate: 5 views in 2 parts" "" "cannot be split into 2 parts of at least 4 views" "$FLEXVI" validate camera --images "$T/set/*.png" --pattern chessboard:9x7:20 --cache "$T/cache"
expect_error "validate: --split foo" "" "--split foo is not a split" "$FLEXVI" validate camera --images "$T/set/*.png" --pattern chessboard:9x7:20 --split foo
expect_error "validate: --split 1" "" "number of parts must be a whole number from 2" "$FLEXVI" validate camera --images "$T/set/*.png" --pattern chessboard:9x7:20 --split interleaved:1
expect_error "validate: --min-runs above --runs" "" "--min-runs 50 is above --runs 10" "$FLEXVI" validate camera --images "$T/set/*.png" --pattern chessboard:9x7:20 --runs 10 --min-runs 50
"$FLEXVI" synth camera --out "$T/set16" --views 16 --seed 6 >/dev/null 2>&1 || bad "synth camera (16 views)"
if "$FLEXVI" validate camera --images "$T/set16/*.png" --pattern chessboard:9x7:20 --split interleaved --runs 10 --json >"$T/validate.json" 2>"$T/validate.err"; then
  /usr/bin/python3 - "$T/validate.json" <<'PY' && ok || bad "validate --json: keys or values"
import json, math, sys
j = json.load(open(sys.argv[1]))
for k in ("observed_px", "noise_only_px", "ratio", "ratio_se", "model_error_px"):
    assert math.isfinite(j[k]) and j[k] >= 0, k
assert j["runs"] == 10 and isinstance(j["verdict"], str) and j["verdict"]
assert len(j["pairs"]) == 1 and j["pairs"][0]["parts"] == [1, 2]
# the model error is the excess in quadrature
assert abs(j["model_error_px"] - math.sqrt(max(0, j["observed_px"] ** 2 - j["noise_only_px"] ** 2))) < 1e-9
PY
else
  bad "validate camera on 16 rendered views: $(tail -1 "$T/validate.err")"
fi
# flexvi validate stereo: too few pairs a part is one line; on the real pairs, the JSON's
# three measures (left, right, rig) are finite and the model error is the excess.
expect_error "validate stereo: 5 pairs in 2 parts" "" "5 pairs cannot be split into 2 parts of at least 5 pairs: take at least 10 pairs showing the target in both images" "$FLEXVI" validate stereo --left "$T/set/*.png" --right "$T/set16/*.png" --pattern chessboard:9x7:20 --cache "$T/cache"
if [ -n "$SHARED" ] && [ -d "$SHARED/stereo-chessboard-9x7" ]; then
  D="$SHARED/stereo-chessboard-9x7"
  if "$FLEXVI" validate stereo --left "$D/cam1_*.jpg" --right "$D/cam2_*.jpg" --pattern chessboard:9x7:20 --cache "$T/cache" --split interleaved --runs 20 --json >"$T/validate_stereo.json" 2>"$T/validate_stereo.err"; then
    /usr/bin/python3 - "$T/validate_stereo.json" <<'PY' && ok || bad "validate stereo --json: keys or values"
import json, math, sys
j = json.load(open(sys.argv[1]))
for m in ("left", "right", "rig"):
    for k in ("observed_px", "noise_only_px", "ratio", "ratio_se", "model_error_px"):
        assert math.isfinite(j[m][k]) and j[m][k] >= 0, (m, k)
    assert abs(j[m]["model_error_px"] - math.sqrt(max(0, j[m]["observed_px"] ** 2 - j[m]["noise_only_px"] ** 2))) < 1e-9
assert j["runs"] == 20 and j["unit"] == "mm" and 400 < j["rig_depth"] < 1500, j["rig_depth"]
assert len(j["parts_detail"]) == 2 and sum(p["pairs"] for p in j["parts_detail"]) >= 100
assert all(0.05 < p["left_noise_sigma_px"] < 0.5 for p in j["parts_detail"])
PY
  else
    bad "validate stereo on the real pairs: $(tail -1 "$T/validate_stereo.err")"
  fi
fi
# compare camera gives no scale, and says why, for files without uncertainty (bare cameras).
if "$FLEXVI" compare camera "$T/set/true_camera.yaml" "$T/set16/true_camera.yaml" >"$T/cmp.txt" 2>&1 &&
   grep -q "^scale: none: A carries no uncertainty" "$T/cmp.txt" &&
   "$FLEXVI" compare camera "$T/set/true_camera.yaml" "$T/set16/true_camera.yaml" --json |
     /usr/bin/python3 -c 'import json,sys; j=json.load(sys.stdin); assert j["scale"] is None and "no uncertainty" in j["scale_absent_reason"]'; then
  ok
else
  bad "compare camera: no scale line for files without uncertainty: $(cat "$T/cmp.txt")"
fi
# --- Issue 24: memory, time, leftovers; one line, no library text --------------------------
# Images written without OpenCV: a grey PNG, a float32 TIFF, a PAM whose header claims 301 MP.
python3 - "$T" <<'PY'
import struct, sys, zlib
t = sys.argv[1]
def png(path, w, h):
    def chunk(k, d): return struct.pack('>I', len(d)) + k + d + struct.pack('>I', zlib.crc32(k + d) & 0xffffffff)
    raw = b''.join(b'\0' + bytes([128]) * w for _ in range(h))
    open(path, 'wb').write(b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, 0, 0, 0, 0)) +
                           chunk(b'IDAT', zlib.compress(raw)) + chunk(b'IEND', b''))
png(t + '/one.png', 1, 1)
w = h = 64
data = struct.pack('<%df' % (w * h), *([0.5] * (w * h)))
tags = [(256, 3, w), (257, 3, h), (258, 3, 32), (259, 3, 1), (262, 3, 1), (273, 4, 8 + 2 + 12 * 10 + 4),
        (277, 3, 1), (278, 3, h), (279, 4, len(data)), (339, 3, 3)]
ifd = struct.pack('<H', len(tags)) + b''.join(struct.pack('<HHII', k, ty, 1, v) if ty == 4 else struct.pack('<HHIHH', k, ty, 1, v, 0)
                                              for k, ty, v in tags) + struct.pack('<I', 0)
open(t + '/f32.tif', 'wb').write(b'II*\0' + struct.pack('<I', 8) + ifd + data)
open(t + '/big.pam', 'wb').write(b'P7\nWIDTH 20000\nHEIGHT 15050\nDEPTH 1\nMAXVAL 255\nENDHDR\n' + bytes(4096))
PY
one_line() {  # the last expect_error's stderr held one line only (no [ WARN ] or decoder text before it)
  [ "$(wc -l <"$T/stderr")" -eq 1 ] && ok || bad "$1: more than one line on stderr: $(head -c 400 "$T/stderr")"
}
# Maps sized from the camera file: 20000 x 20000 took 3 GB; with 1.5 GB of address space
# the refusal must come from the size check, not from running out of memory.
sed 's/image_width: [0-9]*/image_width: 20000/; s/image_height: [0-9]*/image_height: 20000/' "$CAM" >"$T/cam20k.yaml"
expect_error "undistort: camera file for 20000x20000 images" "$T/u24" "is 1360x1024 but camera file" \
  bash -c 'ulimit -v 1500000; exec "$@"' _ "$FLEXVI" undistort --camera "$T/cam20k.yaml" --images "$T/set/img_00[01].png" --out-dir "$T/u24"
grep -q "20000x20000" "$T/stderr" && ok || bad "undistort names the camera's size: $(cat "$T/stderr")"
sed 's/image_width: [0-9]*/image_width: 20000/; s/image_height: [0-9]*/image_height: 20000/' "$T/rig.yaml" >"$T/rig20k.yaml"
echo "$T/set/img_000.png,$T/set/img_001.png" >"$T/pair24.txt"
expect_error "rectify: stereo file for 20000x20000 images" "$T/r24" "is for 20000x20000 images" \
  bash -c 'ulimit -v 1500000; exec "$@"' _ "$FLEXVI" rectify --stereo "$T/rig20k.yaml" --pairs "$T/pair24.txt" --out-dir "$T/r24"
expect_error "rectify --maps without images: 400 MP maps" "$T/r25" "over flexvi's limit of 150 megapixels" \
  bash -c 'ulimit -v 1500000; exec "$@"' _ "$FLEXVI" rectify --stereo "$T/rig20k.yaml" --maps --out-dir "$T/r25"
expect_error "PAM header of 301 megapixels" "$T/c24.yaml" "301 megapixels" \
  bash -c 'ulimit -v 1500000; exec "$@"' _ "$FLEXVI" detect --pattern chessboard:9x7:20 --images "$T/big.pam" --no-cache -o "$T/c24.yaml"
one_line "PAM header of 301 megapixels"
expect_error "float32 TIFF: no [ WARN ] line" "$T/c25.json" "samples of more than 16 bits" "$FLEXVI" detect --pattern chessboard:9x7:20 --images "$T/f32.tif" --no-cache -o "$T/c25.json"
one_line "float32 TIFF"
expect_error "1x1 PNG" "$T/c26.json" "is 1x1 pixels, too small to show a target" "$FLEXVI" detect --pattern chessboard:9x7:20 --images "$T/one.png" --no-cache -o "$T/c26.json"
# Corrupt PNG and JPEG data is flexvi's one line, with nothing from libpng or libjpeg
# before it (OpenCV's decoders printed "libpng error: IDAT: CRC error", "Corrupt JPEG
# data: ..."): a bad CRC, image data cut short, a corrupt CMYK JPEG (libjpeg wrote it:
# 16x16, base64 below) and a corrupt Exif-oriented one.
python3 - "$T" "$SHARED" <<'PY'
import base64, os, struct, sys, zlib
t, shared = sys.argv[1], sys.argv[2]
png = open(t + '/set/img_000.png', 'rb').read()
i = png.find(b'IDAT') - 4
n = struct.unpack('>I', png[i:i + 4])[0]
bad = bytearray(png); bad[i + 8 + n] ^= 0x24  # the IDAT chunk's CRC
open(t + '/crc.png', 'wb').write(bad)
def chunk(k, d): return struct.pack('>I', len(d)) + k + d + struct.pack('>I', zlib.crc32(k + d) & 0xffffffff)
open(t + '/cut.png', 'wb').write(png[:i] + chunk(b'IDAT', png[i + 8:i + 8 + n // 3]) + png[i + 12 + n:])
def flip_scan(jpeg):
    d = bytearray(jpeg)
    for k in range(d.rfind(b'\xff\xda') + 20, len(d) - 4, 13):
        if d[k] != 0xff and d[k - 1] != 0xff and d[k] ^ 0x5a != 0xff: d[k] ^= 0x5a
    return bytes(d)
cmyk = base64.b64decode('/9j/7gAOQWRvYmUAZAAAAAAA/9sAQwAQCwwODAoQDg0OEhEQExgoGhgWFhgxIyUdKDozPTw5Mzg3QEhcTkBEV0U3OFBtUVdfYmdoZz5NcXlwZHhcZWdj/8AAFAgAEAAQBEMRAE0RAFkRAEsRAP/EAB8AAAEFAQEBAQEBAAAAAAAAAAABAgMEBQYHCAkKC//EALUQAAIBAwMCBAMFBQQEAAABfQECAwAEEQUSITFBBhNRYQcicRQygZGhCCNCscEVUtHwJDNicoIJChYXGBkaJSYnKCkqNDU2Nzg5OkNERUZHSElKU1RVVldYWVpjZGVmZ2hpanN0dXZ3eHl6g4SFhoeIiYqSk5SVlpeYmZqio6Slpqeoqaqys7S1tre4ubrCw8TFxsfIycrS09TV1tfY2drh4uPk5ebn6Onq8fLz9PX29/j5+v/aAA4EQwBNAFkASwAAPwCGyRLHwxcu6qTLH5KqWxkv8vHrgEnHtR/yTn/qI/b/APtj5ez/AL6znf7dK437H7VwsMW+nXcf2fw7Fbr5e66lVSrfe2j5iR+IUfj70f8AJOf+oj9v/wC2Pl7P++s53+3Sj7H7Veh07f8Aw1Jqif8AINsEf1mkTb+CnP8A33/nFH/JOf8AqI/b/wDtj5ez/vrOd/t0roPsftRpkW/FOuwbnXoLMBtlpGBggffbDEg9em38qP8AknP/AFEft/8A2x8vZ/31nO/26UfY/auu0zTt+Plr/9k=')
open(t + '/cmyk_bad.jpg', 'wb').write(flip_scan(cmyk))
real = shared + '/stereo-chessboard-9x7/cam1_014.jpg'
if os.path.exists(real):  # Exif orientation 6 in an APP1 segment
    tiff = b'II*\0' + struct.pack('<IHHHIHH', 8, 1, 0x112, 3, 1, 6, 0) + struct.pack('<I', 0)
    app1 = b'Exif\0\0' + tiff
    jpeg = open(real, 'rb').read()
    open(t + '/exif_bad.jpg', 'wb').write(flip_scan(jpeg[:2] + b'\xff\xe1' + struct.pack('>H', len(app1) + 2) + app1 + jpeg[2:]))
PY
expect_error "PNG with a bad CRC" "$T/c28.json" "holds corrupt PNG data ('IDAT: CRC error')" "$FLEXVI" detect --pattern chessboard:9x7:20 --images "$T/crc.png" --no-cache -o "$T/c28.json"
one_line "PNG with a bad CRC"
grep -q "crc.png" "$T/stderr" && ok || bad "the corrupt PNG is named: $(cat "$T/stderr")"
expect_error "PNG with its image data cut short" "$T/c29.json" "holds corrupt PNG data" "$FLEXVI" detect --pattern chessboard:9x7:20 --images "$T/cut.png" --no-cache -o "$T/c29.json"
one_line "PNG with its image data cut short"
expect_error "corrupt CMYK JPEG" "$T/c30.json" "cmyk_bad.jpg' holds corrupt JPEG data" "$FLEXVI" detect --pattern chessboard:9x7:20 --images "$T/cmyk_bad.jpg" --no-cache -o "$T/c30.json"
one_line "corrupt CMYK JPEG"
expect_error "corrupt CMYK JPEG (undistort reads unchanged)" "$T/u30" "holds corrupt JPEG data" "$FLEXVI" undistort --camera "$CAM" --images "$T/cmyk_bad.jpg" --out-dir "$T/u30"
one_line "corrupt CMYK JPEG (undistort reads unchanged)"
if [ -s "$T/exif_bad.jpg" ]; then
  expect_error "corrupt Exif-oriented JPEG" "$T/c31.json" "holds corrupt JPEG data" "$FLEXVI" detect --pattern chessboard:9x7:20 --images "$T/exif_bad.jpg" --no-cache -o "$T/c31.json"
  one_line "corrupt Exif-oriented JPEG"
fi
expect_error "chessboard:2x2" "$T/c27.json" "at least 3 x 3 inner corners" "$FLEXVI" detect --pattern chessboard:2x2:20 --images "$T/set/img_000.png" --no-cache -o "$T/c27.json"
expect_error "board --dpi 10 (markers under a pixel a module)" "$T/b24.png" "give a higher --dpi" "$FLEXVI" board charuco:11x8:20:15:DICT_5X5_100 -o "$T/b24.png" --dpi 10
expect_error "board of 1.6e7 x 1e7 pixels (int overflow)" "$T/b25.png" "give a lower --dpi" "$FLEXVI" board charuco:40x25:1000:999:DICT_4X4_1000 -o "$T/b25.png" --dpi 10000
expect_error "aprilgrid board of 1 m tags" "$T/b26.png" "give a lower --dpi" "$FLEXVI" board aprilgrid:6x6:1000:0.3 -o "$T/b26.png" --dpi 10000
# A camera with fx = 1e-100 (positive, legal in a camera file) wrote null coordinates.
sed 's/data: \[ [0-9.e+]*, 0\., \([0-9.e+]*\), 0\., [0-9.e+]*,/data: [ 1.0e-100, 0., \1, 0., 2598.,/' "$CAM" >"$T/fx_tiny.yaml"
grep -q '1.0e-100' "$T/fx_tiny.yaml" || bad "test setup: fx unchanged"
expect_error "synth camera with fx = 1e-100" "$T/s24" "has a focal length under 1 pixel" "$FLEXVI" synth camera --out "$T/s24" --views 2 --camera "$T/fx_tiny.yaml"
sed 's/data: \[ \([0-9.e+]*\), 0\., [0-9.e+]*,/data: [ \1, 0., -1.0e+06,/' "$CAM" >"$T/cx_far.yaml"
grep -q -- '-1.0e+06' "$T/cx_far.yaml" || bad "test setup: cx unchanged"
expect_error "locate with cx = -1e6" "$T/l24.json" "principal point (-1e+06, 506) is far outside" "$FLEXVI" locate --camera "$T/cx_far.yaml" --pattern chessboard:9x7:20 --images "$T/set/img_000.png" --no-cache -o "$T/l24.json"
for o in "--distance 1e308" "--rotation-noise 1e300" "--max-rotation 1e300" "--max-rotation -1e300" "--translation-noise 1e300" "--half-turn-deg 1e300"; do
  expect_error "synth handeye $o" "$T/h24.json" "${o%% *}: must be in" "$FLEXVI" synth handeye -o "$T/h24.json" $o
done
# SIGTERM at several moments of a long synth: nothing left (a staging folder was left in
# 2 of 3 tries: the interrupt removed it while the synth created it again).
mkdir -p "$T/term"
for delay in 0.2 0.6 1.0 1.5 2.5; do
  "$FLEXVI" synth camera --out "$T/term/syn" --views 500 >/dev/null 2>&1 &
  pid=$!
  sleep "$delay"
  kill -TERM "$pid"
  wait "$pid"
  rc=$?
  [ "$rc" -eq 143 ] && [ -z "$(ls -A "$T/term")" ] && ok || bad "SIGTERM after ${delay}s of synth camera: exit $rc, left: $(ls -A "$T/term" | tr '\n' ' ')"
done
# ChArUco sizes that do not fit the board (exit 0 and an RMS near 200 px before).
"$FLEXVI" synth camera --out "$T/charuco" --views 4 --seed 2 --pattern charuco:11x8:20:15:DICT_5X5_100 >/dev/null 2>&1 || bad "synth camera (ChArUco)"
"$FLEXVI" calibrate camera --pattern charuco:11x8:20:15:DICT_5X5_100 --images "$T/charuco/*.png" --no-cache -o "$T/ch_ok.yaml" --bootstrap-samples 10 >/dev/null 2>&1 && ok || bad "calibrate the ChArUco set with its size"
expect_error "ChArUco 8x11 for an 11x8 board" "$T/ch1.yaml" "the markers fit charuco:11x8, the size transposed" "$FLEXVI" calibrate camera --pattern charuco:8x11:20:15:DICT_5X5_100 --images "$T/charuco/*.png" --no-cache -o "$T/ch1.yaml"
expect_error "ChArUco 12x9 for an 11x8 board" "$T/ch2.yaml" "are not where charuco:12x9 places them" "$FLEXVI" calibrate camera --pattern charuco:12x9:20:15:DICT_5X5_100 --images "$T/charuco/*.png" --no-cache -o "$T/ch2.yaml"
expect_error "ChArUco 10x7 for an 11x8 board" "$T/ch3.yaml" "ids up to 43, but charuco:10x7 has 35 markers" "$FLEXVI" calibrate camera --pattern charuco:10x7:20:15:DICT_5X5_100 --images "$T/charuco/*.png" --no-cache -o "$T/ch3.yaml"
grep -q "11 squares across" "$T/stderr" && ok || bad "the board's width is named: $(cat "$T/stderr")"
# Hostile numbers in every numeric option of synth, board, locate, undistort and rectify:
# done, or one error line with exit code 2 (never 1, a crash, or library text).
for v in 1e308 -1e308 1e-320 -1 0 nan 2147483648 -2147483649; do
  for cmd in "synth camera --out $T/hx --views 1 --blur $v" "synth camera --out $T/hx --views 1 --noise $v" \
             "synth camera --out $T/hx --views $v" "synth camera --out $T/hx --views 1 --min-distance $v" \
             "synth camera --out $T/hx --views 1 --max-distance $v" "synth camera --out $T/hx --views 1 --max-tilt $v" \
             "synth handeye -o $T/hx.json --poses $v" "synth handeye -o $T/hx.json --half-turns $v" \
             "synth handeye -o $T/hx.json --x-rotation-deg $v" "synth handeye -o $T/hx.json --outliers $v" \
             "board charuco:11x8:20:15:DICT_5X5_100 -o $T/hx.png --dpi $v" "board aprilgrid:6x6:25mm:0.3 -o $T/hx.png --dpi $v" \
             "undistort --camera $CAM --images $T/set/img_000.png --out-dir $T/hx --alpha $v" \
             "rectify --stereo $T/rig.yaml --pairs $T/pair24.txt --out-dir $T/hx --lines $v" \
             "locate --camera $CAM --pattern chessboard:9x7:20 --images $T/set/img_000.png --no-cache --min-corners $v"; do
    # shellcheck disable=SC2086
    "$FLEXVI" $cmd >/dev/null 2>"$T/stderr"
    rc=$?
    { [ "$rc" -eq 0 ] || { [ "$rc" -eq 2 ] && [ "$(wc -l <"$T/stderr")" -eq 1 ] && grep -q '^flexvi: error: ' "$T/stderr" &&
      ! grep -qE 'internal error|OpenCV\(|WARN|Assertion' "$T/stderr"; }; } && ok || bad "flexvi $cmd: exit $rc, $(head -c 300 "$T/stderr")"
    rm -rf "$T/hx" "$T/hx.json" "$T/hx.png"
  done
done

# --- Attack round 3 (issue 24) -------------------------------------------------------------
# triangulate: all rows or none (an error on one point left the header on stdout).
# The attack's rig: k1 = 9e5 (under the 1e6 allowed), where undistortion does not converge.
python3 - "$T/rig.yaml" "$T/rig_k1.yaml" <<'PY'
import re, sys
t = open(sys.argv[1]).read()
t = re.sub(r"(D1: !!opencv-matrix.*?data: \[\s*)[^,\]]+", lambda m: m.group(1) + "9.e+05", t, count=1, flags=re.S)
open(sys.argv[2], "w").write(t)
PY
printf "700,500,700,500\n9000000,9000000,650,500\n" >"$T/pts_bad.csv"
expect_error "triangulate: an error leaves stdout empty" "" "flexvi" "$FLEXVI" triangulate --stereo "$T/rig_k1.yaml" --points "$T/pts_bad.csv"
[ ! -s "$T/stdout" ] && ok || bad "triangulate printed before its error: $(head -c 200 "$T/stdout")"
# triangulate: a pair without a finite depth in front of both cameras (zero disparity: rays
# parallel, which printed z = 3.4e21; negative: they meet behind) is refused by its number
# and pixels, and nothing is printed; a good pair keeps its depth, f 250 mm / 50 px.
printf '700,500,650,500\n700,500,700,500\n650,500,700,500\n' >"$T/pts_zero.csv"
expect_error "triangulate: zero and negative disparity" "" "point pair 2 '700,500 / 700,500' (and 1 more of the 3 pairs) has no finite depth in front of both cameras" \
  "$FLEXVI" triangulate --stereo "$T/rig.yaml" --points "$T/pts_zero.csv"
[ ! -s "$T/stdout" ] && ok || bad "triangulate printed a point without a depth: $(head -c 200 "$T/stdout")"
printf '650,500,700,500\n' >"$T/pts_negative.csv"
expect_error "triangulate: negative disparity" "" "point pair 1 '650,500 / 700,500' has no finite depth" "$FLEXVI" triangulate --stereo "$T/rig.yaml" --points "$T/pts_negative.csv"
"$FLEXVI" triangulate --stereo "$T/rig.yaml" --points "$T/pts.csv" 2>/dev/null | tail -1 >"$T/tri_depth.txt"
python3 - "$T/tri_depth.txt" "$CAM" <<'PY' && ok || bad "triangulate: depth of a 50 px disparity: $(cat "$T/tri_depth.txt")"
import re, sys
z = float(open(sys.argv[1]).read().split(",")[2])
fx = float(re.search(r"camera_matrix:.*?data: \[\s*([-0-9.e+]+)", open(sys.argv[2]).read(), re.S).group(1))
assert abs(z - fx * 250 / 50) < 1e-3 * z, (z, fx)
PY
# validate: '--split NAME:' without its number was taken for NAME with the default parts.
expect_error "validate: --split capture-order:" "" "the number of parts after ':' is missing" "$FLEXVI" validate camera --images "$T/set/*.png" --pattern chessboard:9x7:20 --split capture-order:
expect_error "validate: --split interleaved:" "" "the number of parts after ':' is missing" "$FLEXVI" validate camera --images "$T/set/*.png" --pattern chessboard:9x7:20 --split interleaved:
# synth: a board of 1000 x 1000 squares is refused by flexvi, not by OpenCV's assertion.
expect_error "synth camera chessboard:1000x1000" "$T/s_big" "too many squares to render" "$FLEXVI" synth camera --out "$T/s_big" --views 2 --pattern chessboard:1000x1000:0.001
# A JSON syntax error is said by its byte, not in nlohmann's words.
printf '{"poses": [P]}' >"$T/badp.json"
expect_error "pose JSON syntax error" "$T/h.yaml" "a syntax error at byte" "$FLEXVI" calibrate handeye --poses "$T/badp.json" -o "$T/h.yaml"
grep -q "last read" "$T/stderr" && bad "nlohmann's parse text reached the user" || ok

# --- Attack round 3, second part (issue 24) ------------------------------------------------
# OpenCV's reader texts become flexvi's reasons (before: "(nelems == m.total()*m.channels())",
# "(skipSpaces)").
python3 - "$CAM" "$T/short_k.yaml" <<'PY'
import re, sys
t = open(sys.argv[1]).read()
t = re.sub(r"(camera_matrix: !!opencv-matrix.*?data: \[)[^\]]*\]", r"\1 1300., 0., 340. ]", t, count=1, flags=re.S)
open(sys.argv[2], "w").write(t)
PY
expect_error "camera_matrix with 3 numbers" "$T/u5" "its data has 3 numbers; 3x3 needs 9" "$FLEXVI" undistort --camera "$T/short_k.yaml" --images "$T/set/img_000.png" --out-dir "$T/u5"
grep -q 'nelems' "$T/stderr" && bad "OpenCV's nelems text reached the user" || ok
printf '%%YAML:1.0\n---\nimage_width:\t680\n' >"$T/tab.yaml"
expect_error "a tab in a camera file" "$T/u6" "a tab or a stray character where YAML wants spaces" "$FLEXVI" undistort --camera "$T/tab.yaml" --images "$T/set/img_000.png" --out-dir "$T/u6"
grep -q 'skipSpaces' "$T/stderr" && bad "OpenCV's skipSpaces text reached the user" || ok
# A 100000 x 32 strip is refused by its header, before the detector's reduction leaves it
# no rows (before: OpenCV's "(!dsize.empty())").
python3 - "$T/wide.png" <<'PY'
import struct, sys, zlib
w, h = 100000, 32
def chunk(kind, data): return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xffffffff)
raw = b"".join(b"\0" + bytes(w) for _ in range(h))
open(sys.argv[1], "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)) +
                              chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))
PY
expect_error "detect on a 100000 x 32 image" "$T/wide.json" "one side more than 20 times the other" "$FLEXVI" detect --images "$T/wide.png" --pattern chessboard:9x7:20 -o "$T/wide.json" --no-cache
grep -q 'dsize' "$T/stderr" && bad "OpenCV's dsize text reached the user" || ok

# undistort refuses float images as detect does (before: a black 8-bit PNG, exit 0).
python3 - "$CAM" "$T/float.pfm" <<'PY'
import re, struct, sys
cam = open(sys.argv[1]).read()
w = int(re.search(r"image_width: (\d+)", cam).group(1)); h = int(re.search(r"image_height: (\d+)", cam).group(1))
open(sys.argv[2], "wb").write(b"Pf\n%d %d\n-1.0\n" % (w, h) + struct.pack("<f", 0.5) * (w * h))
PY
expect_error "undistort a float PFM" "$T/uf32" "samples of more than 16 bits" "$FLEXVI" undistort --camera "$CAM" --images "$T/float.pfm" --out-dir "$T/uf32"
# A negative or too large --seed is refused (before: -1 became 18446744073709551615).
expect_error "--seed -1" "$T/sh.json" "--seed: must be a whole number in 0..18446744073709551615, not -1" "$FLEXVI" synth handeye -o "$T/sh.json" --seed -1
expect_error "--seed 2^64" "$T/hs.yaml" "must be a whole number in 0..18446744073709551615" "$FLEXVI" calibrate handeye --poses "$T/he.json" -o "$T/hs.yaml" --seed 18446744073709551616
"$FLEXVI" synth handeye -o "$T/sh.json" --seed 18446744073709551615 >/dev/null 2>&1 && ok || bad "--seed 2^64-1 is a seed"
# A board too small (or large) to print (before: a 4 nm SVG board, exit 0).
expect_error "board of 1 nm squares" "$T/tiny.svg" "a square of 1e-06 mm is not a board to print" "$FLEXVI" board chessboard:3x3:0.000001 -o "$T/tiny.svg"
expect_error "aprilgrid of 2 m tags" "$T/big.svg" "a tag of 2000 mm is not a board to print" "$FLEXVI" board aprilgrid:6x6:2m:0.3 -o "$T/big.svg"
# A baseline along the optical axis: rectification is undefined (before: maps written, exit 0).
mkdir -p "$T/rl" "$T/rr" && cp "$T/set/img_000.png" "$T/rl/" && cp "$T/set/img_001.png" "$T/rr/img_000.png"
stereo_file "$T/rig_z.yaml" "0., 0., 80."
expect_error "rectify one camera behind the other" "$T/rz" "degrees from a camera's optical axis" "$FLEXVI" rectify --stereo "$T/rig_z.yaml" --left "$T/rl/img_000.png" --right "$T/rr/img_000.png" --out-dir "$T/rz"
stereo_file "$T/rig_tilt.yaml" "-250., 0., 20."
"$FLEXVI" rectify --stereo "$T/rig_tilt.yaml" --left "$T/rl/img_000.png" --right "$T/rr/img_000.png" --out-dir "$T/rt" >/dev/null 2>&1 && ok || bad "rectify a rig 4.6 degrees off the image plane: $(cat "$T/stderr")"

# --- An output that names an input (attack round 3, issue 24) -----------------------------
# Refused, naming both, and the input left as it was: by path, by a hard link, in a folder.
mkdir -p "$T/io"
cp "$T/set/img_00[0-3].png" "$T/io/" 2>/dev/null || cp "$T"/set/img_00[0-3].png "$T/io/"
cp "$CAM" "$T/io/cam.yaml"
cp "$T/he.json" "$T/io/poses.json"
ln "$T/io/cam.yaml" "$T/io/cam_hard.yaml"
sum_io() { (cd "$T/io" && md5sum img_00[0-3].png cam.yaml poses.json); }
before=$(sum_io)
expect_error "detect -o one of its images" "" "it is the input" "$FLEXVI" detect --images "$T/io/img_*.png" --pattern chessboard:9x7:20 -o "$T/io/img_000.png"
expect_error "locate -o its camera file" "" "it is the input '$T/io/cam.yaml'" "$FLEXVI" locate --camera "$T/io/cam.yaml" --images "$T/io/img_003.png" --pattern chessboard:9x7:20 -o "$T/io/cam.yaml"
expect_error "locate -o a hard link of its camera file" "" "it is the input" "$FLEXVI" locate --camera "$T/io/cam.yaml" --images "$T/io/img_003.png" --pattern chessboard:9x7:20 -o "$T/io/cam_hard.yaml"
expect_error "calibrate handeye -o its pose file" "" "it is the input" "$FLEXVI" calibrate handeye --poses "$T/io/poses.json" -o "$T/io/poses.json" --bootstrap 0
expect_error "compare camera --report one of its files" "" "it is the input" "$FLEXVI" compare camera "$T/io/cam.yaml" "$CAM" --report "$T/io/cam.yaml"
expect_error "undistort --out-dir beside its images" "" "it is the input" "$FLEXVI" undistort --camera "$T/io/cam.yaml" --images "$T/io/img_002.png" --out-dir "$T/io"
[ "$(sum_io)" = "$before" ] && ok || bad "an input was changed by a refused output"
# A report page named .json holds the word "infinity" as text: written, not refused.
"$FLEXVI" calibrate camera --images "$T/set/*.png" --pattern chessboard:9x7:20 -o "$T/rep_cam.yaml" --json >"$T/rep_cam.json" 2>/dev/null || bad "calibrate camera for report"
"$FLEXVI" report "$T/rep_cam.json" -o "$T/page.json" >/dev/null 2>"$T/stderr" && grep -q "<!DOCTYPE html" "$T/page.json" && ok || bad "report -o page.json: $(head -c 300 "$T/stderr")"

# --- Bounded image sets (attack round 3, issue 24) ----------------------------------------
# Sparse files of one size that agree in their first 4 MiB and differ in their last byte:
# refused by their header (none) before either is read whole.
python3 - "$T/sp" <<'PY'
import os, sys
os.makedirs(sys.argv[1])
for i in range(3):
    with open(os.path.join(sys.argv[1], "img_%d.png" % i), "wb") as f:
        f.truncate((1 << 30) - 1); f.seek((1 << 30) - 2); f.write(bytes([i]))
PY
expect_error "sparse 1 GiB files alike in their first 4 MiB" "$T/sp.json" "cannot decode image" timeout 20 "$FLEXVI" detect --images "$T/sp/*.png" --pattern chessboard:9x7:20 --no-cache -o "$T/sp.json"
# A glob through links that lead back into their folder: no folder is entered twice on a path.
mkdir -p "$T/gb" && for i in 0 1 2 3 4 5; do ln -s . "$T/gb/l$i"; done && cp "$T/set/img_000.png" "$T/gb/x.png"
expect_error "a glob through a link loop" "$T/gb.json" "matches no image files" timeout 20 "$FLEXVI" detect --images "$T/gb/*/*/*/*/*/*/*/*/x.png" --pattern chessboard:9x7:20 -o "$T/gb.json"

echo "cli input: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
