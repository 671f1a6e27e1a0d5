#!/usr/bin/env bash
# End-to-end checks of the flexvi command line: results on synthetic truth, and bad
# input giving one line, exit code 2 and no output file.
set -u
FLEXVI=$(readlink -f "$1")
SHARED=${2:-}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
source "$(dirname "$0")/cli_lib.sh"


"$FLEXVI" synth camera --out "$T/set" --views 14 --seed 3 >/dev/null || bad "synth camera failed"
"$FLEXVI" calibrate camera --images "$T/set/*.png" --pattern chessboard:9x7:20 -o "$T/cam.yaml" \
  --ros "$T/cam_ros.yaml" --no-cache --json >"$T/cal.json" 2>/dev/null || bad "calibrate camera failed"
python3 - "$T/cal.json" <<'PY' && ok || bad "calibrate camera JSON against the truth"
import json, sys
r = json.load(open(sys.argv[1]))
for key in ("rms", "image_width", "image_height", "camera_matrix", "distortion_coefficients",
            "std_dev", "views_used", "views_rejected"):
    assert key in r, key
k = r["camera_matrix"]
# The example camera's truth: fx 2600, fy 2598, cx 684, cy 506 (synth/render.cc).
assert abs(k[0][0] - 2600) < 5 and abs(k[1][1] - 2598) < 5, k
assert abs(k[0][2] - 684) < 5 and abs(k[1][2] - 506) < 5, k
assert r["rms"] < 0.2 and len(r["views_used"]) == 14 and r["image_width"] == 1360
assert r["unit"] == "mm"
# Uncertainty: the bootstrap's std devs, the covariance's beside them, convergence.
assert r["std_dev_method"].startswith("bootstrap over views") and r["converged"], r["std_dev_method"]
assert all(isinstance(r["std_dev"][k], float) and r["std_dev"][k] > 0 for k in ("fx", "fy", "cx", "cy", "k3"))
assert all(isinstance(r["std_dev_covariance"][k], float) for k in ("fx", "fy", "cx", "cy"))
PY
"$FLEXVI" calibrate camera --images "$T/set/*.png" --pattern chessboard:9x7:20 -o "$T/cam_k3.yaml" --fix-k3 \
  --std-dev-method covariance --no-cache --json >"$T/cal_k3.json" 2>/dev/null || bad "calibrate camera --fix-k3"
python3 - "$T/cal_k3.json" <<'PY' && ok || bad "a held-fixed parameter is marked fixed, not 0"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["std_dev"]["k3"] == "fixed" and r["std_dev_covariance"]["k3"] == "fixed", r["std_dev"]
assert r["std_dev_method"].startswith("covariance") and r["std_dev"]["fx"] > 0
PY
python3 - "$T/cal.json" "$T/cal_k3.json" <<'PY' && ok || bad "projection uncertainty maps in the JSON, by the std dev method"
import json, sys
for path, how in zip(sys.argv[1:], ("bootstrap over views", "covariance")):
    u = json.load(open(path))["projection_uncertainty"]
    assert u["computed"] and u["method"].startswith(how), u.get("method")
    labels = [m["label"] for m in u["maps"]]
    assert labels == ["boards' median distance", "infinity"], labels
    assert u["maps"][1]["distance"] is None and 200 < u["maps"][0]["distance"] < 2000, u["maps"][0]["distance"]
    cells = [v for m in u["maps"] for row in m["std_dev_px"] for v in row]
    assert len(cells) == 2 * 20 * 15 and all(v is None or 0 < v < 5 for v in cells), len(cells)
PY
"$FLEXVI" calibrate camera --images "$T/set/*.png" --pattern chessboard:9x7:20 -o "$T/cam_d.yaml" --no-cache \
  --std-dev-method covariance --uncertainty-distance 400,2000 --json >"$T/cal_d.json" 2>/dev/null || bad "--uncertainty-distance"
python3 - "$T/cal_d.json" <<'PY' && ok || bad "--uncertainty-distance adds its maps"
import json, sys
u = json.load(open(sys.argv[1]))["projection_uncertainty"]
assert [m["distance"] for m in u["maps"]][1:] == [400, 2000, None], [m["distance"] for m in u["maps"]]
PY
expect_error "a negative uncertainty distance" "$T/cam_neg.yaml" "must be a positive number" "$FLEXVI" calibrate camera \
  --images "$T/set/*.png" --pattern chessboard:9x7:20 -o "$T/cam_neg.yaml" --no-cache --uncertainty-distance=-5
grep -q "k3: fixed" "$T/cam_k3.yaml" && grep -q "std_dev_method" "$T/cam_k3.yaml" && ok || bad "fixed k3 in the camera YAML"
grep -q "camera_matrix" "$T/cam.yaml" && grep -q "distortion_model: plumb_bob" "$T/cam_ros.yaml" && ok || bad "output files"

# Reports: declared with the other outputs (a bad report path leaves no camera file), and
# refused input leaves no page.
expect_error "report into a missing folder" "$T/cam_rep.yaml" "does not exist (create it first)" "$FLEXVI" calibrate camera --images "$T/set/*.png" \
  --pattern chessboard:9x7:20 -o "$T/cam_rep.yaml" --no-cache --report "$T/no_such_folder/r.html"
echo '{"rms": 1}' >"$T/not_a_result.json"
expect_error "report of a JSON that is no result" "$T/not_a_result.html" "has no report_kind" "$FLEXVI" report "$T/not_a_result.json" -o "$T/not_a_result.html"
expect_error "report of a file that is not JSON" "$T/garbage.html" "is a YAML file: flexvi report reads a result JSON" "$FLEXVI" report "$T/cam.yaml" -o "$T/garbage.html"
expect_error "compare with a missing camera" "$T/cmp_missing.html" "does not exist" "$FLEXVI" compare camera "$T/cam.yaml" \
  "$T/no_such.yaml" --report "$T/cmp_missing.html"
"$FLEXVI" compare camera "$T/cam.yaml" "$T/cam.yaml" --json >"$T/cmp_same.json" || bad "compare camera"
python3 - "$T/cmp_same.json" <<'PY' && ok || bad "a camera compared with itself differs by nothing"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["max_px"] < 1e-6 and r["rotation_deg"] < 1e-6 and r["pixels_compared"] > 100, r["max_px"]
PY

"$FLEXVI" detect --images "$T/set/img_00*.png" --pattern chessboard:9x7:20 -o "$T/det.json" \
  --draw "$T/drawn" --no-cache 2>/dev/null && [ -s "$T/det.json" ] && [ -s "$T/drawn/img_000.png" ] && ok || bad "detect"
"$FLEXVI" undistort --camera "$T/cam.yaml" --images "$T/set/img_000.png" --out-dir "$T/undist" >/dev/null \
  && [ -s "$T/undist/img_000.png" ] && ok || bad "undistort"
# A second run uses the cache.
"$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/set/*.png" -o "$T/c1.yaml" --cache "$T/cache" >/dev/null 2>&1
"$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/set/*.png" -o "$T/c2.yaml" --cache "$T/cache" >/dev/null 2>&1
[ "$(ls "$T/cache" | wc -l)" -eq 14 ] && ok || bad "cache holds one entry per image"

expect_error "glob matches nothing" "$T/o1.yaml" "matches no image files" "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/set/*.bmp" -o "$T/o1.yaml"
expect_error "missing folder" "$T/o2.yaml" "does not exist: check the image path" "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/nope/*.png" -o "$T/o2.yaml"
expect_error "wrong pattern" "$T/o3.yaml" "was found in none of the 3 images" "$FLEXVI" calibrate camera --images "$T/set/img_00[0-2].png" --pattern chessboard:8x5:20 -o "$T/o3.yaml" --no-cache
expect_error "malformed pattern" "$T/o4.yaml" "is not of the form kind:COLSxROWS:SPACING" "$FLEXVI" calibrate camera --images "$T/set/*.png" --pattern 9x7 -o "$T/o4.yaml"
expect_error "no --pattern" "$T/o9.yaml" "--pattern is required" "$FLEXVI" calibrate camera --images "$T/set/*.png" -o "$T/o9.yaml" --no-cache
expect_error "too few views" "$T/o5.yaml" "calibration needs at least 3" "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/set/img_00[01].png" -o "$T/o5.yaml" --no-cache
expect_error "unknown option" "$T/o6.yaml" "--frobnicate" "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/set/*.png" --frobnicate -o "$T/o6.yaml"
mkdir -p "$T/corrupt" && cp "$T/set/img_000.png" "$T/set/img_001.png" "$T/set/img_002.png" "$T/corrupt/" && echo junk >"$T/corrupt/img_003.png"
expect_error "corrupt image" "$T/o7.yaml" "cannot decode image" "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/corrupt/*.png" -o "$T/o7.yaml" --no-cache
expect_error "output folder missing" "$T/no/o8.yaml" "does not exist (create it first)" "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/set/*.png" -o "$T/no/o8.yaml" --no-cache
expect_error "missing camera file" "$T/u" "camera file" "$FLEXVI" undistort --camera "$T/none.yaml" --images "$T/set/img_000.png" --out-dir "$T/u"

# The demo: recovered values against the truth in std devs, and what that means.
"$FLEXVI" demo --out "$T/demo" --views 16 --seed 2 >"$T/demo.txt" 2>/dev/null || bad "demo"
python3 - "$T/demo.txt" <<'PY' && ok || bad "demo compares with the truth in std devs"
import sys
lines = open(sys.argv[1]).read().splitlines()
rows = {l.split()[0]: l.split() for l in lines if l.split() and l.split()[0] in ("fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3")}
assert len(rows) == 9, lines
for name, r in rows.items():
    true, est, err, sd, z, z_ideal = map(float, r[1:7])
    assert abs(err - (est - true)) < 2e-6 * (1 + abs(true)), r
    # On the true corners plus independent noise the std devs hold.
    assert abs(z_ideal) < 4.5, r
assert any(l.startswith("meaning: ") for l in lines)
assert any("corners rejected" in l or "no corner rejected" in l for l in lines)
PY

# Hand-eye from a synthetic pose set: the truth is in the file.
"$FLEXVI" synth handeye -o "$T/he.json" --seed 2 >/dev/null || bad "synth handeye"
"$FLEXVI" calibrate handeye --poses "$T/he.json" -o "$T/he.yaml" --json >"$T/he_out.json" 2>/dev/null || bad "calibrate handeye"
python3 - "$T/he.json" "$T/he_out.json" <<'PY' && ok || bad "hand-eye result against the truth"
import json, sys
truth = json.load(open(sys.argv[1]))["truth"]["T_flange_camera"]
r = json.load(open(sys.argv[2]))
x = r["T_flange_camera"]
assert max(abs(x[i][3] - truth[i][3]) for i in range(3)) < 2.0, (x, truth)
assert max(abs(x[i][j] - truth[i][j]) for i in range(3) for j in range(3)) < 0.005
assert "translation_variance_sum" in r and r["unit"] == "mm" and len(r["quaternion_xyzw"]) == 4
assert r["std_dev_method"].startswith("bootstrap over poses") and len(r["std_dev"]["translation"]) == 3
assert max(abs(x[i][3] - truth[i][3]) / r["std_dev"]["translation"][i] for i in range(3)) < 5
assert r["std_dev_covariance"] is not None and r["solver"]["converged"]
PY
# Hand-eye from images: robot poses made for a known X from the synthetic set's truth.
python3 - "$T/set/ground_truth.json" "$T/robot.json" <<'PY' || bad "robot pose file"
import json, math, sys
gt = json.load(open(sys.argv[1]))
def mul(a, b): return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]
def inv(t):
    r = [[t[j][i] for j in range(3)] for i in range(3)]
    p = [-sum(r[i][k] * t[k][3] for k in range(3)) for i in range(3)]
    return [r[0] + [p[0]], r[1] + [p[1]], r[2] + [p[2]], [0, 0, 0, 1]]
c, s = math.cos(0.4), math.sin(0.4)
X = [[c, -s, 0, 30], [s, c, 0, -60], [0, 0, 1, 110], [0, 0, 0, 1]]          # T_flange_camera
C = [[1, 0, 0, 800], [0, -1, 0, 200], [0, 0, -1, -100], [0, 0, 0, 1]]       # T_base_target
poses = [{"T_base_flange": mul(mul(C, inv(v["T_camera_target"])), inv(X))} for v in gt["views"]]
json.dump({"units": "mm", "poses": poses, "truth_T_flange_camera": X}, open(sys.argv[2], "w"))
PY
"$FLEXVI" calibrate handeye --images "$T/set/*.png" --camera "$T/set/true_camera.yaml" --robot-poses "$T/robot.json" \
  --pattern chessboard:9x7:20 --cache "$T/cache" -o "$T/he_img.yaml" --json >"$T/he_img.json" 2>/dev/null || bad "calibrate handeye from images"
python3 - "$T/robot.json" "$T/he_img.json" <<'PY' && ok || bad "hand-eye from images against the truth"
import json, sys
truth = json.load(open(sys.argv[1]))["truth_T_flange_camera"]
x = json.load(open(sys.argv[2]))["T_flange_camera"]
assert max(abs(x[i][3] - truth[i][3]) for i in range(3)) < 1.0, (x, truth)
r = json.load(open(sys.argv[2]))
assert "refined on its corners" in r["std_dev_method"] and r["std_dev_covariance"] is None, r["std_dev_method"]
assert max(abs(x[i][j] - truth[i][j]) for i in range(3) for j in range(3)) < 0.002
PY
printf '{"units": "mm", "poses": [{"T_base_flange": [[1.3,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]], "T_object_camera": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}, {"T_base_flange": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]], "T_object_camera": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}, {"T_base_flange": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]], "T_object_camera": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]}' >"$T/bad_rot.json"
expect_error "non-orthonormal rotation" "$T/h1.yaml" "rotation is not orthonormal" "$FLEXVI" calibrate handeye --poses "$T/bad_rot.json" -o "$T/h1.yaml"
python3 -c "import json,sys; d=json.load(open(sys.argv[1])); d['poses']=d['poses'][:2]; json.dump(d,open(sys.argv[2],'w'))" "$T/he.json" "$T/two.json"
expect_error "fewer than three poses" "$T/h2.yaml" "hand-eye calibration needs at least 3" "$FLEXVI" calibrate handeye --poses "$T/two.json" -o "$T/h2.yaml"
expect_error "missing pose file" "$T/h3.yaml" "cannot read" "$FLEXVI" calibrate handeye --poses "$T/none.json" -o "$T/h3.yaml"
"$FLEXVI" synth handeye -o "$T/flat.json" --max-rotation 0.5 --rotation-noise 0 --translation-noise 0 >/dev/null
expect_error "degenerate motions" "$T/h4.yaml" "degenerate motions" "$FLEXVI" calibrate handeye --poses "$T/flat.json" -o "$T/h4.yaml"
"$FLEXVI" calibrate handeye --poses "$T/flat.json" -o "$T/h5.yaml" --allow-degenerate >/dev/null 2>&1 && grep -q "warnings" "$T/h5.yaml" && ok || bad "--allow-degenerate keeps the warning"

# True intrinsics on the synthetic set: the files and their columns.
"$FLEXVI" experiment true-intrinsics --pattern chessboard:9x7:20 --images "$T/set/*.png" --cache "$T/cache" --out "$T/ti" --runs 12 --size 6 \
  --sizes 4,8 >/dev/null 2>&1 || bad "experiment true-intrinsics"
head -1 "$T/ti/runs.csv" | grep -q '^rms,fx,fy,cx,cy,k1,k2,p1,p2,k3' && [ "$(wc -l <"$T/ti/runs.csv")" -eq 13 ] && ok || bad "runs.csv"
python3 - "$T/ti/summary.json" <<'PY' && ok || bad "true-intrinsics summary.json"
import json, sys
s = json.load(open(sys.argv[1]))
p = s["parameters"]
for k in ("rms", "fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"):
    assert {"mean", "std", "runs_kept", "runs_dropped"} <= set(p[k]), k
assert abs(p["fx"]["mean"] - 2600) < 10 and len(s["spread_vs_size"]) == 2 and "all_images" in s
# Which model the runs used, and the default model's calibration beside it.
assert s["model"].startswith("OpenCV") and abs(s["all_images_default_model"]["fx"]["value"] - 2600) < 10, s["model"]
PY
grep -q '^unit: mm' "$T/ti/camera.yaml" && grep -q '^pattern: "chessboard:9x7:20mm"' "$T/ti/camera.yaml" \
  && grep -q '^intrinsics_std_dev:' "$T/ti/camera.yaml" && grep -q '^std_dev_method:' "$T/ti/camera.yaml" \
  && grep -q '^method: "true intrinsics: means of .* model OpenCV' "$T/ti/camera.yaml" && ok || bad "true-intrinsics camera.yaml"
if command -v gnuplot >/dev/null; then [ -s "$T/ti/hist_fx.png" ] && [ -s "$T/ti/spread_vs_size.png" ] && ok || bad "figures"; fi
expect_error "subset larger than the views" "$T/ti2/summary.json" "subsets of 40 need at least that many" "$FLEXVI" experiment true-intrinsics --pattern chessboard:9x7:20 --images "$T/set/*.png" --cache "$T/cache" --out "$T/ti2" --size 40

# Hand-eye outliers on a synthetic set with planted outlier poses.
"$FLEXVI" synth handeye -o "$T/heo.json" --outliers 3 --seed 5 >/dev/null
"$FLEXVI" experiment handeye-outliers --poses "$T/heo.json" --evaluate "$T/he.json" --reject-poses --out "$T/heo" >/dev/null 2>&1 || bad "experiment handeye-outliers"
python3 - "$T/heo/summary.json" "$T/heo.json" <<'PY' && ok || bad "handeye-outliers summary against the planted outliers"
import json, sys
s = json.load(open(sys.argv[1]))
planted = json.load(open(sys.argv[2]))["truth"]["outlier_poses"]
for k in ("optimal_threshold", "var_sum_before", "var_sum_after", "T_flange_camera", "comparison"):
    assert k in s, k
assert set(planted) <= set(s["pose_rejection"]["rejected_poses"]), (planted, s["pose_rejection"])
assert len(s["pose_rejection"]["var_sum_out_of_sample"]) == 1
assert len(s["comparison"]) == 5 and len(s["comparison"][0]["var_sum_out_of_sample"]) == 1
assert s["cross_validation"]["held_out_poses"] == 20
PY
"$FLEXVI" calibrate handeye --poses "$T/heo.json" --outliers precision -o "$T/heo.yaml" >"$T/heo_out.txt" 2>&1 && grep -q "outlier_elimination_threshold" "$T/heo.yaml" && grep -q "^movements kept:" "$T/heo_out.txt" && grep -q "Var_sum over all 20 poses" "$T/heo_out.txt" && ok || bad "calibrate handeye --outliers precision"

# Stereo bad input.
cat >"$T/small_cam.yaml" <<'YAML'
%YAML:1.0
---
image_width: 800
image_height: 600
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1500., 0., 400., 0., 1500., 300., 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
YAML
"$FLEXVI" synth camera --out "$T/small" --camera "$T/small_cam.yaml" --views 4 --min-distance 800 --max-distance 1000 >/dev/null 2>&1 || bad "synth with a camera file"
expect_error "stereo image sizes differ" "$T/s1.yaml" "both cameras must have one image size" "$FLEXVI" calibrate stereo --pattern chessboard:9x7:20 --left "$T/set/img_00[0-3].png" --right "$T/small/*.png" -o "$T/s1.yaml" --no-cache
mkdir -p "$T/other" && cp "$T/set/img_000.png" "$T/other/view_900.png"
expect_error "no common pairs" "$T/s2.yaml" "share no number" "$FLEXVI" calibrate stereo --pattern chessboard:9x7:20 --left "$T/set/img_00[0-3].png" --right "$T/other/*.png" -o "$T/s2.yaml" --no-cache
printf '%s,%s\n' "$T/set/img_000.png" "$T/set/missing.png" >"$T/pairs.txt"
expect_error "pairs list names a missing file" "$T/s3.yaml" "names a missing file" "$FLEXVI" calibrate stereo --pattern chessboard:9x7:20 --pairs "$T/pairs.txt" -o "$T/s3.yaml"
printf '%s\n' "$T/set/img_000.png,$T/set/img_002.png" "$T/set/img_001.png,$T/set/img_003.png" >"$T/two_pairs.txt"
expect_error "too few pairs" "$T/s4.yaml" "stereo calibration needs at least 3" "$FLEXVI" calibrate stereo --pattern chessboard:9x7:20 --pairs "$T/two_pairs.txt" -o "$T/s4.yaml" --no-cache

# --- Hostile outputs and resources (issue 10; docs/bad-input.md) ---
# expect_unchanged NAME FILE CONTENT CMD...: exit 2 and FILE still holds CONTENT.
expect_unchanged() {
  local name=$1 file=$2 content=$3
  shift 3
  timeout 120 "$@" >"$T/stdout" 2>"$T/stderr"
  local rc=$?
  if [ "$rc" -ne 2 ]; then bad "$name: exit code $rc, want 2"; cat "$T/stderr"; return; fi
  if [ "$(cat "$file")" != "$content" ]; then bad "$name: $file was changed"; return; fi
  ok
}
# Shell injection through an output path: gnuplot is started without a shell.
mkdir -p "$T/inj"
(cd "$T/inj" && "$FLEXVI" experiment handeye-outliers --poses "$T/heo.json" --out "x';touch PWNED;'" >/dev/null 2>"$T/inj.err") \
  && [ -s "$T/inj/x';touch PWNED;'/summary.json" ] && [ ! -e "$T/inj/PWNED" ] && [ ! -e PWNED ] && ok || bad "shell injection through --out"
grep -q "threshold sweep" "$T/inj.err" && ok || bad "handeye-outliers reports progress"
if command -v gnuplot >/dev/null; then [ -s "$T/inj/x';touch PWNED;'/var_sum_vs_threshold.png" ] && ok || bad "figures in a folder with quotes"; fi
# Script injection through a pose file's units: a newline and system(...) reach no script.
python3 - "$T/heo.json" "$T/units.json" "$T/inj/PWNED2" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
d["units"] = "mm'\nsystem('touch %s')\n#`touch %s`" % (sys.argv[3], sys.argv[3])
json.dump(d, open(sys.argv[2], "w"))
PY
"$FLEXVI" experiment handeye-outliers --poses "$T/units.json" --out "$T/inj/units" >/dev/null 2>&1
[ ! -e "$T/inj/PWNED2" ] && ok || bad "script injection through the pose file's units"
# Unbounded time and memory: stated limits, checked before the work.
expect_error "thresholds beyond the limit" "$T/thr" "the limit is 1000" timeout 20 "$FLEXVI" experiment handeye-outliers --poses "$T/heo.json" --out "$T/thr" --thresholds 0:1e12:1e-3
expect_error "thresholds nan" "$T/thr" "is not from:to:step with finite numbers" "$FLEXVI" experiment handeye-outliers --poses "$T/heo.json" --out "$T/thr" --thresholds 0:nan:1
"$FLEXVI" synth handeye -o "$T/many.json" --poses 1001 --seed 4 >/dev/null || bad "synth 1001 poses"
expect_error "all pairs beyond the pose limit" "$T/many.yaml" "all pairs are limited to 1000 poses" timeout 60 "$FLEXVI" calibrate handeye --poses "$T/many.json" -o "$T/many.yaml"
"$FLEXVI" calibrate handeye --poses "$T/many.json" --pairs consecutive -o "$T/many.yaml" >/dev/null 2>&1 && ok || bad "1001 poses, consecutive pairs"
expect_error "outlier experiment beyond the pose limit" "$T/many_out" "takes at most 300 poses" timeout 60 "$FLEXVI" experiment handeye-outliers --poses "$T/many.json" --out "$T/many_out"
python3 - "$T/set/img_000.png" "$T/huge.png" <<'PY'
import struct, sys, zlib
b = bytearray(open(sys.argv[1], "rb").read())
b[16:24] = struct.pack(">II", 20000, 15059)          # IHDR width, height
b[29:33] = struct.pack(">I", zlib.crc32(bytes(b[12:29])))
open(sys.argv[2], "wb").write(b)
PY
expect_error "image beyond the pixel limit" "$T/huge.yaml" "flexvi decodes at most 150 megapixels" timeout 20 "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/huge.png" -o "$T/huge.yaml" --no-cache
grep -q "megapixels" "$T/stderr" && ok || bad "pixel limit message"
expect_error "undistort beyond the pixel limit" "$T/huge_u" "flexvi decodes at most 150 megapixels" timeout 20 "$FLEXVI" undistort --camera "$T/cam.yaml" --images "$T/huge.png" --out-dir "$T/huge_u"
for k in $(seq 5000); do echo "set/img_000.png"; done >"$T/dups.txt"
expect_error "one image listed 5000 times" "$T/dups.yaml" "are the same file" timeout 20 "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/dups.txt" -o "$T/dups.yaml" --no-cache
mkdir -p "$T/copies" && cp "$T"/set/img_00[0-4].png "$T/copies/" && cp "$T/set/img_001.png" "$T/copies/copy.png"
expect_error "a copy under another name" "$T/copies.yaml" "hold the same image" "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/copies" -o "$T/copies.yaml" --no-cache
# Damaged outputs: a later output's failure leaves the earlier ones as they were.
echo old >"$T/keep.yaml" && mkdir -p "$T/a_folder"
expect_unchanged "camera: --ros onto a folder" "$T/keep.yaml" old "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/set/*.png" --cache "$T/cache" -o "$T/keep.yaml" --ros "$T/a_folder"
expect_unchanged "stereo: --ros-right onto a folder" "$T/keep.yaml" old "$FLEXVI" calibrate stereo --pattern chessboard:9x7:20 --left "$T/set/*.png" --right "$T/set/*.png" -o "$T/keep.yaml" --ros-right "$T/a_folder"
expect_unchanged "two outputs on one file" "$T/keep.yaml" old "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/set/*.png" --cache "$T/cache" -o "$T/keep.yaml" --ros "$T/./keep.yaml"
echo old >"$T/link_target.yaml" && ln -s "$T/link_target.yaml" "$T/link.yaml"
expect_unchanged "-o onto a symlink" "$T/link_target.yaml" old "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/set/*.png" --cache "$T/cache" -o "$T/link.yaml"
[ -L "$T/link.yaml" ] && ok || bad "the symlink was replaced"
mkfifo "$T/fifo.yaml"
expect_error "-o onto a FIFO" "$T/none" "it is not a regular file" timeout 60 "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/set/*.png" --cache "$T/cache" -o "$T/fifo.yaml"
[ -p "$T/fifo.yaml" ] && ok || bad "the FIFO was replaced"
expect_error "-o onto a device" "$T/none" "it is not a regular file" "$FLEXVI" synth handeye -o /dev/null
# Per-image outputs: every image or none, and no folder before the inputs are checked.
expect_error "undistort with a corrupt image" "$T/u_corrupt" "cannot decode image" "$FLEXVI" undistort --camera "$T/cam.yaml" --images "$T/corrupt" --out-dir "$T/u_corrupt"
expect_error "detect --draw with a corrupt image" "$T/d_corrupt" "cannot decode image" "$FLEXVI" detect --pattern chessboard:9x7:20 --images "$T/corrupt" --no-cache --draw "$T/d_corrupt" -o "$T/d_corrupt.json"
[ ! -e "$T/d_corrupt.json" ] && ok || bad "detect wrote its JSON"
expect_error "stereo-repeatability with missing images" "$T/sr_bad" "does not exist: check the image path" "$FLEXVI" experiment stereo-repeatability --pattern chessboard:9x7:20 --left "$T/nope/*.png" --right "$T/set/*.png" --out "$T/sr_bad"
expect_error "true-intrinsics with a bad pattern" "$T/ti_bad" "is not of the form kind:COLSxROWS:SPACING" "$FLEXVI" experiment true-intrinsics --images "$T/set/*.png" --pattern 9x7 --out "$T/ti_bad"
mkdir -p "$T/u_keep" && echo old >"$T/u_keep/img_000.png"
expect_unchanged "undistort into a folder: nothing replaced on failure" "$T/u_keep/img_000.png" old "$FLEXVI" undistort --camera "$T/cam.yaml" --images "$T/corrupt" --out-dir "$T/u_keep"
[ -z "$(ls -A "$T/inj" | grep flexvi-)" ] && [ -z "$(ls -A "$T" | grep flexvi-)" ] && ok || bad "temporaries left behind"
# SIGKILL at random moments: the output is the old file or the whole new one.
"$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/set/*.png" --cache "$T/cache" -o "$T/ref.yaml" >/dev/null 2>&1
for delay in 0.05 0.2 0.4 0.7 1.0; do
  echo old >"$T/killed.yaml"
  "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$T/set/*.png" --cache "$T/cache" -o "$T/killed.yaml" >/dev/null 2>&1 &
  pid=$!
  sleep "$delay"
  kill -9 "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
  # (the files differ only in their calibration_time)
  if [ "$(cat "$T/killed.yaml")" = old ] || cmp -s <(grep -v calibration_time "$T/killed.yaml") <(grep -v calibration_time "$T/ref.yaml"); then
    ok
  else
    bad "SIGKILL after ${delay}s left a damaged file"
  fi
done

# AprilGrid (Kalibr's board): a printable board, rendered partial views, a calibration
# against the rendering's true camera (fx 2600, cx 684 px).
G=aprilgrid:6x6:25mm:0.3
"$FLEXVI" board $G -o "$T/grid.png" --dpi 300 >/dev/null && "$FLEXVI" board $G -o "$T/grid.svg" >/dev/null \
  && python3 -c "import struct,sys; d=open(sys.argv[1],'rb').read(24); assert struct.unpack('>II', d[16:24]) == (2982, 2982)" "$T/grid.png" \
  && grep -q 'width="252.5mm"' "$T/grid.svg" && ok || bad "board aprilgrid png and svg"
"$FLEXVI" synth camera --out "$T/grid_set" --pattern $G --views 14 --seed 4 --min-visible 0.3 >/dev/null \
  && "$FLEXVI" calibrate camera --images "$T/grid_set/*.png" --pattern $G -o "$T/grid_cam.yaml" --no-cache --json \
    >"$T/grid_cam.json" 2>/dev/null && python3 - "$T/grid_cam.json" <<'PY' && ok || bad "calibrate camera from partial AprilGrid views"
import json, sys
r = json.load(open(sys.argv[1]))
k = r["camera_matrix"]
assert r["rms"] < 0.1, r["rms"]
assert abs(k[0][0] - 2600) < 3 and abs(k[0][2] - 684) < 3 and abs(k[1][2] - 506) < 3, k
PY
# The minimum of corners a view: views below it are left out with the reason.
"$FLEXVI" calibrate camera --images "$T/grid_set/*.png" --pattern $G -o "$T/grid_cam2.yaml" --no-cache --min-corners 100 \
  --json >"$T/grid_cam2.json" 2>/dev/null && python3 - "$T/grid_cam.json" "$T/grid_cam2.json" <<'PY' && ok || bad "--min-corners leaves views out with the reason"
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:3])
assert len(b["views_used"]) < len(a["views_used"]), (len(a["views_used"]), len(b["views_used"]))
assert all("at least 100 needed" in v["reason"] for v in b["views_rejected"] if "reason" in v), b["views_rejected"][:2]
PY
"$FLEXVI" experiment true-intrinsics --pattern $G --images "$T/grid_set/*.png" --no-cache --out "$T/grid_ti" --runs 8 --size 8 \
  >/dev/null 2>&1 && python3 -c "import json,sys; s=json.load(open(sys.argv[1])); assert abs(s['parameters']['fx']['mean'] - 2600) < 5, s['parameters']['fx']" \
  "$T/grid_ti/summary.json" && ok || bad "experiment true-intrinsics on AprilGrid views"
# A chessboard to print (issue 23): the PNG carries its dpi (pHYs, its CRC checked by zlib),
# its squares are 20 mm at 300 dpi = 236.22 px (12 x 10 squares with the margin: 2835 x 2362
# px); the SVG is in millimetres (240 x 200 mm).
"$FLEXVI" board chessboard:9x7:20 -o "$T/chess.png" --dpi 300 >"$T/chess.out" && "$FLEXVI" board chessboard:9x7:20 -o "$T/chess.svg" >/dev/null \
  && grep -q "236.22 pixels a square = 20 mm at 300 dpi" "$T/chess.out" \
  && grep -q 'width="240mm" height="200mm" viewBox="0 0 240 200"' "$T/chess.svg" \
  && python3 - "$T/chess.png" <<'PY' && ok || bad "board chessboard png (pHYs) and svg (mm)"
import struct, sys, zlib
d = open(sys.argv[1], "rb").read()
assert struct.unpack(">II", d[16:24]) == (2835, 2362), struct.unpack(">II", d[16:24])
i = d.index(b"pHYs")
n, = struct.unpack(">I", d[i - 4:i])
x, y, unit = struct.unpack(">IIB", d[i + 4:i + 13])
crc, = struct.unpack(">I", d[i + 4 + n:i + 8 + n])
assert n == 9 and unit == 1 and x == y == round(300 / 0.0254), (n, x, y, unit)
assert crc == zlib.crc32(d[i:i + 4 + n]), "pHYs CRC"
assert abs(x * 0.0254 - 300) < 0.01
PY
expect_error "board of a circle grid" "$T/b.png" "draws chessboards" "$FLEXVI" board circles:4x11:15 -o "$T/b.png"
expect_error "aprilgrid spacing out of range" "$T/b2.png" "fraction of the tag" "$FLEXVI" board aprilgrid:6x6:25:1.5 -o "$T/b2.png"

if [ -n "$SHARED" ] && [ -d "$SHARED/stereo-chessboard-9x7" ]; then
  D="$SHARED/stereo-chessboard-9x7"
  "$FLEXVI" calibrate stereo --pattern chessboard:9x7:20 --left "$D/cam1_*.jpg" --right "$D/cam2_*.jpg" -o "$T/stereo.yaml" \
    --ros-left "$T/left_ros.yaml" --ros-right "$T/right_ros.yaml" --cache "$T/cache" --json >"$T/stereo.json" 2>/dev/null || bad "calibrate stereo (real)"
  python3 - "$T/stereo.json" <<'PY' && ok || bad "stereo JSON"
import json, sys
r = json.load(open(sys.argv[1]))
for k in ("rms", "M1", "D1", "M2", "D2", "R", "T", "E", "F", "pairs"):
    assert k in r, k
# F against the file's own M1, M2, R, T: F ~ M2^-T [T]x R M1^-1 (up to scale).
def mul(a, b): return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
def tr(a): return [list(x) for x in zip(*a)]
def inv_k(k):  # inverse of an upper-triangular camera matrix with skew 0
    fx, cx, fy, cy = k[0][0], k[0][2], k[1][1], k[1][2]
    return [[1 / fx, 0, -cx / fx], [0, 1 / fy, -cy / fy], [0, 0, 1]]
t = r["T"]
tx = [[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]]
f = mul(mul(tr(inv_k(r["M2"])), mul(tx, r["R"])), inv_k(r["M1"]))
scale = f[2][2]
assert max(abs(f[i][j] / scale - r["F"][i][j]) / max(1e-12, abs(r["F"][i][j])) for i in range(3) for j in range(3)
           if abs(r["F"][i][j]) > 1e-9) < 1e-6, (f, r["F"])
rejected = [p for p in r["pairs"] if not p["used"]]
# About a third of these captures are not simultaneous; each rejection says why.
assert 20 <= len(rejected) <= 60 and all(p["reason"] for p in rejected), len(rejected)
assert r["rms"] < 0.3
# The metric depth step, kept by its 5-fold cross-validation on these pairs (measured:
# held-out bias -0.0055 mm without, -0.0004 with; MAE 0.0352, 0.0346), a small focal scale.
cv = r["metric_cross_validation"]
assert len(cv["folds"]) == 5 and cv["applied"] == (r["focal_scale"] != 1), cv
assert 0.98 < r["focal_scale"] < 1.02 and r["focal_scale"] != 1, r["focal_scale"]
# Held out, neighbours of 20.0 mm squares triangulate within the issue's goal.
assert cv["mae_with"] < 0.045 and abs(cv["bias_with"]) < 0.005, cv
# Coverage of camera 1 (left): no corner left of x = 156 px or below y = 935 px.
left = r["coverage"]["left"]
assert 150 < left["corners_x"][0] < 160 and 930 < left["corners_y"][1] < 940, left
assert any("left of x" in w for w in left["warnings"]) and any("below y" in w for w in left["warnings"])
PY
  python3 - "$T/stereo.json" "$T/left_ros.yaml" "$T/right_ros.yaml" <<'PY' && ok || bad "ROS stereo camera_info files"
import json, math, re, sys
r = json.load(open(sys.argv[1]))
def matrix(text, key):
    m = re.search(key + r":\s*rows: (\d+)\s*cols: (\d+)\s*data: \[([^\]]*)\]", text)
    return [float(x) for x in m.group(3).split(",")]
left, right = (open(f).read() for f in sys.argv[2:4])
p1, p2 = matrix(left, "projection_matrix"), matrix(right, "projection_matrix")
# ROS's StereoCameraModel: baseline = -Tx / fx' in metres; the rig's is 53 mm.
baseline_m = -p2[3] / p2[0]
assert abs(baseline_m - math.sqrt(sum(x * x for x in r["T"])) / 1000) < 1e-9, baseline_m
assert 0.05 < baseline_m < 0.056 and p1[3] == 0 and p1[0] == p2[0], (p1, p2)
# Rectification rotations, not the identity of a single-camera file.
r1 = matrix(left, "rectification_matrix")
assert abs(r1[0] - 1) > 1e-6 and abs(sum(x * x for x in r1) - 3) < 1e-9, r1
assert matrix(right, "camera_matrix")[0] == r["M2"][0][0]
PY
  python3 - "$T/stereo.json" <<'PY' && ok || bad "stereo std devs in JSON"
import json, sys
r = json.load(open(sys.argv[1]))
# Std devs of both cameras and the rig, the covariance's beside them.
assert r["std_dev_method"].startswith("bootstrap over pairs") and r["converged"]
rig, rig_cov = r["std_dev"]["rig"], r["std_dev_covariance"]["rig"]
assert len(rig["rotation_vector_deg"]) == 3 and len(rig["T"]) == 3 and 0 < rig["baseline"] < 1, rig
assert 0 < rig_cov["baseline"] < rig["baseline"], rig_cov
assert all(r["std_dev"][c]["fx"] > 0 for c in ("M1_D1", "M2_D2"))
assert abs(r["baseline"] - sum(t * t for t in r["T"]) ** 0.5) < 1e-9
PY
  grep -q "rig_std_dev:" "$T/stereo.yaml" && grep -q "M2_D2_std_dev_covariance:" "$T/stereo.yaml" && ok || bad "stereo YAML std devs"
  "$FLEXVI" calibrate stereo --pattern chessboard:9x7:20 --left "$D/cam1_*.jpg" --right "$D/cam2_*.jpg" -o "$T/stereo_plain.yaml" \
    --no-metric-scale --opencv-corners --std-dev-method covariance --cache "$T/cache" --json >"$T/stereo_plain.json" 2>/dev/null || bad "calibrate stereo --no-metric-scale --opencv-corners"
  python3 - "$T/stereo_plain.json" "$T/stereo.json" <<'PY' && ok || bad "stereo without the metric step, on OpenCV's corners"
import json, sys
plain, default = (json.load(open(f)) for f in sys.argv[1:3])
assert plain["focal_scale"] == 1 and plain["metric_bias_after"] is None, plain["focal_scale"]
assert plain["metric_cross_validation"] is None
assert plain["std_dev_method"].startswith("covariance") and plain["std_dev"] == plain["std_dev_covariance"]
# cornerSubPix's corners fit the model less well than the symmetry-refined ones.
assert plain["rms"] > default["rms"], (plain["rms"], default["rms"])
PY
  "$FLEXVI" check stereo --pattern chessboard:9x7:20 --stereo "$T/stereo.yaml" --left "$D/cam1_2*.jpg" --right "$D/cam2_2*.jpg" --cache "$T/cache" --json \
    >"$T/check.json" 2>/dev/null || bad "check stereo"
  python3 - "$T/check.json" <<'PY' && ok || bad "check stereo: 20.0 mm squares"
import json, sys
c = json.load(open(sys.argv[1]))
assert c["pairs_checked"] >= 10 and c["nominal"] == 20
assert c["mean_abs_error"] < 0.1 and abs(c["mean_error"]) < 0.03, c
# Per pair: the two cameras' own target poses predict the pair's bias (measured r = 0.75).
p = c["pairs"]
assert len(p) == c["pairs_checked"]
import statistics
m = [x["mean_error"] for x in p]; q = [x["predicted_bias"] for x in p]
assert statistics.correlation(m, q) > 0.5, statistics.correlation(m, q)
PY
  "$FLEXVI" experiment stereo-repeatability --pattern chessboard:9x7:20 --left "$D/cam1_*.jpg" --right "$D/cam2_*.jpg" --cache "$T/cache" \
    --out "$T/srep" --runs 2 --subsets 5 --subset-size 15 >/dev/null 2>&1 || bad "experiment stereo-repeatability"
  python3 - "$T/srep/summary.json" <<'PY' && ok || bad "stereo-repeatability summary.json"
import json, sys
s = json.load(open(sys.argv[1]))
for kind in ("repeatable", "plain"):
    v = s["F_variance"][kind]
    # (StereoRepeatabilityTest recomputes the variances from the runs.)
    assert len(v) == 9 and all(x >= 0 for x in v), v
PY
  "$FLEXVI" rectify --stereo "$T/stereo.yaml" --left "$D/cam1_014.jpg" --right "$D/cam2_014.jpg" --out-dir "$T/rect" >/dev/null \
    && [ -s "$T/rect/cam1_014_rectified.png" ] && ok || bad "rectify"
  echo "$D/cam1_014.jpg,$D/cam2_014.jpg" >"$T/rect_pairs.txt"
  "$FLEXVI" rectify --stereo "$T/stereo.yaml" --pairs "$T/rect_pairs.txt" --out-dir "$T/rect_p" >/dev/null \
    && cmp -s "$T/rect/cam1_014_rectified.png" "$T/rect_p/cam1_014_rectified.png" && ok || bad "rectify --pairs"
  "$FLEXVI" triangulate --pattern chessboard:9x7:20 --stereo "$T/stereo.yaml" --left "$D/cam1_014.jpg" --right "$D/cam2_014.jpg" --cache "$T/cache" \
    2>/dev/null | tail -n +2 | wc -l | grep -q '^63$' && ok || bad "triangulate the target's 63 corners"
  "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$D/cam1_0*.jpg" -o "$T/real.yaml" \
    --cache "$T/cache" --json >"$T/real.json" 2>/dev/null || bad "real calibration failed"
  "$FLEXVI" calibrate camera --pattern chessboard:9x7:20 --images "$D/cam[12]_0[0-4]*.jpg" -o "$T/both.yaml" \
    --cache "$T/cache" --json >"$T/both.json" 2>"$T/both.err" || bad "calibrate camera on both cameras' images"
  python3 - "$T/both.json" <<'PY' && grep -q "look like more than one camera" "$T/both.err" && ok || bad "two cameras in one set are warned about"
import json, sys
m = json.load(open(sys.argv[1]))["mixed_cameras"]
# cam1 and cam2 fit one model nearly as well as two (measured RMS 0.142 against 0.141 px):
# the shared frame numbers give them away.
assert m["checked"] and m["looks_mixed"] and len(m["groups"]) == 2 and m["shared_numbers"] >= 10, m
PY
  python3 - "$T/real.json" <<'PY' && ok || bad "real calibration result"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["rms"] < 0.5, r["rms"]
# 20.0 mm squares: the recovered board bow is a fraction of a millimetre.
assert abs(r["board_warp"]["value"][0]) < 1.5 and abs(r["board_warp"]["value"][1]) < 1.5
assert len(r["views_used"]) >= 25
PY
  # Issue 23: each rejected pair's RMS is its views' own under the final cameras (it was
  # 46-54 px, from poses of the starting cameras; a solvePnP with M1/D1 gives 0.1-0.3 px),
  # and the coverage warnings are among the result's top-level warnings.
  python3 - "$T/stereo.json" <<'PY' && ok || bad "calibrate stereo: rejected pairs' RMS and top-level warnings"
import json, sys
r = json.load(open(sys.argv[1]))
rejected = [p for p in r["pairs"] if not p["used"]]
assert len(rejected) >= 10, len(rejected)
worst = max(max(p["left_rms_px"], p["right_rms_px"]) for p in rejected)
assert worst < 1.0, worst
for side in ("left", "right"):
    for w in r["coverage"][side]["warnings"]:
        assert side + " camera: " + w in r["warnings"], (w, r["warnings"])
assert any(w.startswith("left camera: ") for w in r["warnings"]), r["warnings"]
PY
  # The triangulated CSV as python's csv and numpy read it (a comment in the header row
  # made five fields of it).
  "$FLEXVI" triangulate --pattern chessboard:9x7:20 --stereo "$T/stereo.yaml" --left "$D/cam1_014.jpg" --right "$D/cam2_014.jpg" \
    --cache "$T/cache" >"$T/tri.csv" 2>/dev/null
  # Debian's python3 (numpy is python3-numpy), as readme_cli_test.py.
  PY3=/usr/bin/python3
  [ -x "$PY3" ] || PY3=python3
  "$PY3" - "$T/tri.csv" <<'PY' && ok || bad "triangulate CSV read by csv and numpy"
import csv, sys
import numpy
rows = list(csv.reader(open(sys.argv[1])))
assert rows[0] == ["x_mm", "y_mm", "z_mm", "epipolar_px"], rows[0]
assert len(rows) == 64 and all(len(r) == 4 for r in rows)
a = numpy.genfromtxt(sys.argv[1], delimiter=",", names=True)
assert a.dtype.names == ("x_mm", "y_mm", "z_mm", "epipolar_px") and len(a) == 63
# Neighbouring corners of the 20 mm board triangulate 20 mm apart.
d = numpy.hypot(numpy.hypot(a["x_mm"][1:9] - a["x_mm"][:8], a["y_mm"][1:9] - a["y_mm"][:8]), a["z_mm"][1:9] - a["z_mm"][:8])
assert abs(d.mean() - 20) < 0.1 and (a["z_mm"] > 0).all(), d
try:
    import pandas
    f = pandas.read_csv(sys.argv[1])
    assert list(f.columns) == ["x_mm", "y_mm", "z_mm", "epipolar_px"] and len(f) == 63
except ImportError:
    pass
PY
  python3 - "$T/both.json" "$T/both.err" <<'PY' && ok || bad "camera: coverage and mixed-set warnings at the top level and on stderr"
import json, sys
r = json.load(open(sys.argv[1]))
err = open(sys.argv[2]).read()
expected = r["coverage"]["warnings"] + [r["mixed_cameras"]["warning"]]
assert expected and all(w in r["warnings"] for w in expected), (expected, r["warnings"])
assert all("flexvi: warning: " + w in err for w in r["warnings"]), err
PY
  "$FLEXVI" report "$T/both.json" -o "$T/both.html" >/dev/null 2>&1
  python3 - "$T/both.json" "$T/both.html" <<'PY' && ok || bad "camera report: every warning once in its Summary"
import html, json, sys
r = json.load(open(sys.argv[1]))
summary = html.unescape(open(sys.argv[2]).read().split('<section id="summary">', 1)[1].split("</section>", 1)[0])
assert all(summary.count(w) == 1 for w in r["warnings"]), [(w[:40], summary.count(w)) for w in r["warnings"]]
PY
else
  echo "SKIP: ../shared/data not found; real-image CLI checks skipped"
fi

# Hand-eye outlier experiment (issue 23): a pose left without a kept movement is a warning
# in summary.json, on stdout and stderr, and in the report's Summary.
# (Seed 3's planted outliers leave poses 1 and 6 without one.)
"$FLEXVI" synth handeye -o "$T/heo3.json" --outliers 3 --seed 3 >/dev/null
"$FLEXVI" experiment handeye-outliers --poses "$T/heo3.json" --out "$T/heo_w" --report "$T/heo_w.html" >"$T/heo_w.out" 2>"$T/heo_w.err"
python3 - "$T/heo_w/summary.json" "$T/heo_w.out" "$T/heo_w.err" "$T/heo_w.html" <<'PY' && ok || bad "handeye-outliers: poses without a kept movement warned"
import html, json, sys
s = json.load(open(sys.argv[1]))
out, err, page = (open(f).read() for f in sys.argv[2:5])
poses = s["poses_without_kept_movements"]
assert poses, "the planted outliers leave poses without a kept movement"
assert len(s["warnings"]) == 1 and "left without any kept movement" in s["warnings"][0], s["warnings"]
assert all(str(p) in s["warnings"][0] for p in poses), (poses, s["warnings"])
w = s["warnings"][0]
assert "warning: " + w in out and "flexvi: warning: " + w in err
summary = page.split('<section id="summary">', 1)[1].split("</section>", 1)[0]
assert '<p class="warning">' in summary and "left without any kept movement" in html.unescape(summary), summary[:2000]
PY

echo "cli: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
