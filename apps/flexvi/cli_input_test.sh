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

echo "cli input: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
