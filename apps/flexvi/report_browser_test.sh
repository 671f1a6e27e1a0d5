#!/usr/bin/env bash
# Opens each kind of HTML report in headless Chromium, as a person would, and checks that
# it rendered: a screenshot of plausible size, the expected sections in the DOM, no broken
# images (no <img> outside data: URIs, every <svg> closed), no script, no network. Skips
# (exit 0 with a message) where Chromium is absent. With SHOTS_DIR set, keeps the
# screenshots there (docs/figures/ came from such a run on ../shared/data).
set -u
FLEXVI=$(readlink -f "$1")
SHARED=${2:-}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0
fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }

CHROMIUM=""
for c in chromium chromium-browser google-chrome; do
  if command -v "$c" >/dev/null 2>&1; then CHROMIUM=$c; break; fi
done
if [ -z "$CHROMIUM" ]; then
  echo "SKIP: chromium is not installed (apt-get install chromium): reports not opened in a browser"
  exit 0
fi
if ! command -v gnuplot >/dev/null 2>&1; then
  echo "SKIP: gnuplot is not installed: the reports would hold notes instead of figures"
  exit 0
fi

# check NAME HTML SECTION_ID...
check() {
  local name=$1 html=$2
  shift 2
  if [ ! -s "$html" ]; then bad "$name: no report written"; return; fi
  local opened=$(grep -c '<svg' "$html") closed=$(grep -c '</svg>' "$html")
  if [ "$opened" -lt 1 ] || [ "$opened" -ne "$closed" ]; then bad "$name: $opened <svg> and $closed </svg>"; return; fi
  if grep -q '<img' "$html" && grep -o '<img[^>]*src="[^"]*' "$html" | grep -vq 'src="data:'; then
    bad "$name: an <img> that is not inline"; return
  fi
  if grep -qi '<script\|<link\|https\?://[^w]' "$html"; then bad "$name: script, link or network address"; return; fi
  if grep -q 'Figure not drawn' "$html"; then bad "$name: a figure was not drawn"; grep -o 'Figure not drawn[^<]*' "$html" | head -3; return; fi
  local home="$T/home-$name"
  mkdir -p "$home"
  HOME=$home timeout 120 "$CHROMIUM" --headless --no-sandbox --disable-gpu --disable-dev-shm-usage \
    --no-first-run --hide-scrollbars --window-size=1200,4000 --screenshot="$T/$name.png" "file://$html" \
    >"$T/$name.log" 2>&1
  HOME=$home timeout 120 "$CHROMIUM" --headless --no-sandbox --disable-gpu --disable-dev-shm-usage \
    --no-first-run --dump-dom "file://$html" >"$T/$name.dom" 2>>"$T/$name.log"
  if [ ! -s "$T/$name.png" ]; then bad "$name: no screenshot"; tail -5 "$T/$name.log"; return; fi
  local size=$(stat -c %s "$T/$name.png")
  if [ "$size" -lt 40000 ]; then bad "$name: screenshot only $size bytes (blank page?)"; return; fi
  for id in "$@"; do
    if ! grep -q "<section id=\"$id\">" "$T/$name.dom"; then bad "$name: section $id not in the rendered page"; return; fi
  done
  local svgs=$(grep -o '<svg' "$T/$name.dom" | wc -l)
  if [ "$svgs" -ne "$opened" ]; then bad "$name: $svgs figures rendered of $opened"; return; fi
  if [ -n "${SHOTS_DIR:-}" ]; then cp "$T/$name.png" "$SHOTS_DIR/"; fi
  ok
}

CAMERA_IDS="summary parameters views worst-views residuals coverage distortion uncertainty rejected poses"

# Synthetic camera, the comparison of two calibrations of it, and the report of the saved JSON.
"$FLEXVI" synth camera --out "$T/set" --views 14 --seed 3 >/dev/null 2>&1 || bad "synth camera failed"
"$FLEXVI" calibrate camera --images "$T/set/*.png" --pattern chessboard:9x7:20 -o "$T/cam.yaml" --no-cache \
  --std-dev-method covariance --json --report "$T/camera.html" >"$T/cam.json" 2>/dev/null || bad "calibrate camera failed"
check camera "$T/camera.html" $CAMERA_IDS
# The three worst views are drawn over their images (inline JPEGs), none said unreadable.
if [ "$(grep -o 'alt="view over its image"' "$T/camera.html" | wc -l)" -eq 3 ] && ! grep -q 'the image could not be read' "$T/camera.html"; then ok
else bad "camera: the 3 worst views over their images"; fi
"$FLEXVI" report "$T/cam.json" -o "$T/camera_again.html" >/dev/null || bad "flexvi report failed"
if cmp -s "$T/camera.html" "$T/camera_again.html"; then ok; else
  # Figure ids are numbered per process: equal up to them.
  if diff <(sed 's/f[0-9]*-//g' "$T/camera.html") <(sed 's/f[0-9]*-//g' "$T/camera_again.html") >/dev/null; then ok; else
    bad "flexvi report of the JSON differs from --report"; fi
fi
"$FLEXVI" calibrate camera --images "$T/set/*.png" --pattern chessboard:9x7:20 -o "$T/cam_k3.yaml" --no-cache \
  --fix-k3 --std-dev-method covariance >/dev/null 2>&1 || bad "calibrate camera --fix-k3 failed"
"$FLEXVI" compare camera "$T/cam.yaml" "$T/cam_k3.yaml" --report "$T/compare.html" >/dev/null || bad "compare camera failed"
check compare-camera "$T/compare.html" summary difference-map

# Hand-eye on synthetic poses, and its outlier experiment.
"$FLEXVI" synth handeye -o "$T/poses.json" --poses 16 --outliers 2 >/dev/null 2>&1 || bad "synth handeye failed"
"$FLEXVI" calibrate handeye --poses "$T/poses.json" -o "$T/he.yaml" --bootstrap 50 --report "$T/handeye.html" \
  >/dev/null 2>&1 || bad "calibrate handeye failed"
check handeye "$T/handeye.html" summary result movements poses
"$FLEXVI" experiment handeye-outliers --poses "$T/poses.json" --out "$T/heo" --report "$T/heo.html" >/dev/null 2>&1 ||
  bad "experiment handeye-outliers failed"
check handeye-outliers "$T/heo.html" summary sweep
"$FLEXVI" experiment true-intrinsics --images "$T/set/*.png" --pattern chessboard:9x7:20 --out "$T/ti" --runs 12 \
  --size 8 --report "$T/ti.html" >/dev/null 2>&1 || bad "experiment true-intrinsics failed"
check true-intrinsics "$T/ti.html" summary histograms

if [ -n "$SHARED" ] && [ -d "$SHARED/stereo-chessboard-9x7" ]; then
  D="$SHARED/stereo-chessboard-9x7"
  "$FLEXVI" calibrate camera --images "$D/cam1_*.jpg" --pattern chessboard:9x7:20 -o "$T/real_cam1.yaml" \
    --cache "$T/cache" --report "$T/real-camera.html" >/dev/null 2>&1 || bad "real calibrate camera failed"
  check real-camera "$T/real-camera.html" $CAMERA_IDS
  "$FLEXVI" calibrate stereo --left "$D/cam1_*.jpg" --right "$D/cam2_*.jpg" --pattern chessboard:9x7:20 \
    -o "$T/real_stereo.yaml" --cache "$T/cache" --report "$T/real-stereo.html" \
    >/dev/null 2>&1 || bad "real calibrate stereo failed"
  check real-stereo "$T/real-stereo.html" summary rig pairs neighbours rectified \
    $(for s in left right; do for id in $CAMERA_IDS; do [ "$id" = summary ] || echo "$s-$id"; done; done)
  # Both cameras' uncertainty maps were computed (from the bootstrap's resamples).
  if [ "$(grep -c 'least std dev (px)' "$T/real-stereo.html")" -eq 2 ] && ! grep -q 'was not computed' "$T/real-stereo.html"; then ok
  else bad "real-stereo: an uncertainty map per camera"; fi
  "$FLEXVI" compare stereo "$T/real_stereo.yaml" "$T/real_stereo.yaml" --report "$T/real-compare-stereo.html" \
    >/dev/null || bad "compare stereo failed"
  check real-compare-stereo "$T/real-compare-stereo.html" summary rectification left-difference-map
  "$FLEXVI" experiment stereo-repeatability --left "$D/cam1_0[0-3]*.jpg" --right "$D/cam2_0[0-3]*.jpg" \
    --pattern chessboard:9x7:20 --cache "$T/cache" --runs 3 --subsets 3 --subset-size 6 --out "$T/sr" \
    --report "$T/real-stereo-repeatability.html" >/dev/null 2>&1 || bad "real stereo-repeatability failed"
  check real-stereo-repeatability "$T/real-stereo-repeatability.html" summary f-variance t-variance
else
  echo "note: ../shared/data absent: the real-data reports were not opened"
fi

echo "report browser test: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
