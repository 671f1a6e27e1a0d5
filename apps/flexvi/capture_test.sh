#!/usr/bin/env bash
# flexvi capture end to end against Aravis' GigE Vision camera simulator
# (flexvi_simulated_cameras: boards rendered through a known camera): list, capture,
# calibrate what was captured and recover the camera; a stereo capture whose pairs list
# calibrate stereo reads; refused input gives one line, exit code 2 and no folder.
# Exit code 77 (ctest: skipped) when the simulator cannot run here.
set -u
FLEXVI=$(readlink -f "$1")
SIMULATOR=$(readlink -f "$2")
T=$(mktemp -d)
SIM_PID=""
cleanup() {
  exec 3>&- 2>/dev/null
  if [ -n "$SIM_PID" ]; then kill "$SIM_PID" 2>/dev/null; wait "$SIM_PID" 2>/dev/null; fi
  rm -rf "$T"
}
trap cleanup EXIT
source "$(dirname "$0")/cli_lib.sh"

mkfifo "$T/sim_in"
"$SIMULATOR" --views 12 FLEXVICLI1 FLEXVICLI2 <"$T/sim_in" >"$T/sim_out" 2>"$T/sim_err" &
SIM_PID=$!
exec 3>"$T/sim_in"
# Up to 5 minutes: the simulator waits while another process runs one (simulated_camera.h).
for _ in $(seq 1 3000); do
  grep -qE '^(ready|unavailable)' "$T/sim_out" 2>/dev/null && break
  sleep 0.1
done
if ! grep -q '^ready' "$T/sim_out"; then
  echo "SKIP: Aravis' camera simulator cannot run here: $(cat "$T/sim_out" "$T/sim_err")"
  exit 77
fi
read -r _ CAM1 CAM2 <"$T/sim_out"
CAM2=${CAM2:-}

# --list: the simulated camera, in JSON and as a table.
"$FLEXVI" capture --list --json >"$T/list.json" 2>"$T/list.err" || bad "capture --list --json failed: $(cat "$T/list.err")"
python3 - "$T/list.json" "$CAM1" <<'PY' && ok || bad "capture --list --json does not show $CAM1"
import json, sys
cams = {c["id"]: c for c in json.load(open(sys.argv[1]))}
c = cams[sys.argv[2]]
assert c["vendor"] == "Aravis" and c["model"] == "Fake" and c["serial"] == "FLEXVICLI1", c
assert c["address"] == "127.0.0.1" and c["protocol"] == "GigEVision", c
PY
"$FLEXVI" capture --list 2>/dev/null | grep -q "^$CAM1 .*127.0.0.1" && ok || bad "capture --list table"

# One camera: 12 frames, exposure and gain as read back, then calibrate them.
"$FLEXVI" capture --camera "$CAM1" --count 12 --out "$T/cap" --exposure 5000 --gain 1.5 \
  >"$T/cap.out" 2>"$T/cap.err" || bad "capture --camera failed: $(cat "$T/cap.err")"
python3 - "$T/cap" <<'PY' && ok || bad "capture --camera: files and sidecar"
import json, os, sys
d = sys.argv[1]
s = json.load(open(os.path.join(d, "capture.json")))
assert s["capture_kind"] == "camera" and s["camera"]["serial"] == "FLEXVICLI1"
# The simulator's gain has 1 dB steps: the sidecar holds what the camera took (1), not the 1.5 asked.
assert s["settings"]["exposure_us"] == 5000 and s["settings"]["gain_db"] == 1.0, s["settings"]
assert s["settings"]["width"] == 640 and s["settings"]["height"] == 480
f = s["frames"]
assert [x["file"] for x in f] == ["frame_%03d.png" % i for i in range(12)], f
for a, b in zip(f, f[1:]):
    assert b["frame_id"] in (a["frame_id"] + 1, 1), (a, b)
    assert b["host_timestamp_ns"] > a["host_timestamp_ns"] and b["device_timestamp_ns"] > a["device_timestamp_ns"]
assert all(os.path.getsize(os.path.join(d, x["file"])) > 1000 for x in f)
PY
grep -q "gain 1 dB (asked 1.5)" "$T/cap.out" && ok || bad "capture does not say the camera rounded the gain: $(cat "$T/cap.out")"
"$FLEXVI" calibrate camera --images "$T/cap/*.png" --pattern chessboard:9x7:20 -o "$T/cam.yaml" --no-cache \
  --json >"$T/cal.json" 2>/dev/null || bad "calibrate camera on the captured frames failed"
python3 - "$T/cal.json" <<'PY' && ok || bad "capture -> calibrate camera does not recover the rendered camera"
import json, sys
r = json.load(open(sys.argv[1]))
k = r["camera_matrix"]
# The simulator's camera: fx 700, fy 698, cx 322, cy 236 (flexvi_simulated_cameras).
err = [k[0][0] - 700, k[1][1] - 698, k[0][2] - 322, k[1][2] - 236]
print("capture -> calibrate: fx fy cx cy off by %.3f %.3f %.3f %.3f px, rms %.3f px" % (*err, r["rms"]))
# Tolerance 1.5 px (0.2% of f): 12 views rendered with blur 0.7 px and noise 1 grey level.
assert all(abs(e) < 1.5 for e in err), err
assert len(r["views_used"]) == 12
PY

# Stereo: the pairs list goes to calibrate stereo, which finds the 80 mm baseline.
if [ -n "$CAM2" ]; then
  "$FLEXVI" capture --stereo "$CAM1" "$CAM2" --count 10 --out "$T/st" --max-pair-dt 150 \
    >"$T/st.out" 2>"$T/st.err" || bad "capture --stereo failed: $(cat "$T/st.err")"
  python3 - "$T/st" <<'PY' && ok || bad "capture --stereo: files, pairs list and sidecar"
import json, os, sys
d = sys.argv[1]
s = json.load(open(os.path.join(d, "capture.json")))
assert s["capture_kind"] == "stereo" and s["clock"] == "host" and s["max_pair_dt_ms"] == 150
pairs = s["pairs"]
lines = [l for l in open(os.path.join(d, "pairs.txt")) if l.strip() and not l.startswith("#")]
assert len(lines) == len(pairs) and len(pairs) + len(s["dropped"]) >= 10, (len(lines), len(pairs))
assert len(pairs) >= 8, s["dropped"]
for p, line in zip(pairs, lines):
    l, r = line.strip().split(",")
    assert os.path.isabs(l) and l.endswith(p["left"]) and r.endswith(p["right"])
    assert abs(p["dt_ms"]) <= 150
PY
  "$FLEXVI" calibrate stereo --pairs "$T/st/pairs.txt" --pattern chessboard:9x7:20 -o "$T/st.yaml" --no-cache \
    --json >"$T/stcal.json" 2>/dev/null || bad "calibrate stereo --pairs on the captured pairs failed"
  python3 - "$T/stcal.json" <<'PY' && ok || bad "capture --stereo -> calibrate stereo does not recover the 80 mm baseline"
import json, sys
r = json.load(open(sys.argv[1]))
t = r["T"] if "T" in r else r["translation"]
t = [x[0] if isinstance(x, list) else x for x in t]
print("capture --stereo -> calibrate stereo: T = %.2f %.2f %.2f mm" % tuple(t))
assert abs(t[0] + 80) < 1.0 and abs(t[1]) < 1.0 and abs(t[2]) < 1.0, t
PY
  expect_error "stereo one camera twice" "$T/st2" "one camera" \
    "$FLEXVI" capture --stereo "$CAM1" "$CAM1" --count 2 --out "$T/st2"
else
  echo "note: no network interface besides loopback: the stereo capture is not tested here"
fi

# Refused input: one line, exit code 2, no output folder.
expect_error "stereo one camera by its id and its address" "$T/none" "one camera ('$CAM1', given as '$CAM1' and '127.0.0.1')" \
  "$FLEXVI" capture --stereo "$CAM1" 127.0.0.1 --count 2 --out "$T/none"
expect_error "unknown camera" "$T/none" "no camera 'nope'" "$FLEXVI" capture --camera nope --count 2 --out "$T/none"
expect_error "exposure out of range" "$T/none" "outside" \
  "$FLEXVI" capture --camera "$CAM1" --count 2 --out "$T/none" --exposure 1e9
expect_error "unsupported pixel format" "$T/none" "pixel format" \
  "$FLEXVI" capture --camera "$CAM1" --count 2 --out "$T/none" --pixel-format YUV422
expect_error "two modes" "$T/none" "one of --list" \
  "$FLEXVI" capture --list --camera "$CAM1" --out "$T/none"
expect_error "no --out" "" "--out" "$FLEXVI" capture --camera "$CAM1" --count 2
expect_error "missing parent folder" "$T/no/such" "" "$FLEXVI" capture --camera "$CAM1" --count 2 --out "$T/no/such"

# Aravis' own simulator program (aravis-tools), after ours has stopped (one GigE Vision
# control port on 127.0.0.1): its test ramp, and with every packet lost, the timeout.
exec 3>&-
wait "$SIM_PID" 2>/dev/null
SIM_PID=""
FAKE=$(command -v arv-fake-gv-camera-0.8 || true)
# Aravis' program takes no lock of its own: this script holds flexvi's simulator lock for it
# (another process's simulator on 127.0.0.1 would start as well and answer in turn).
exec 9>>"${TMPDIR:-/tmp}/flexvi-aravis-simulator.lock"
flock -w 300 9 || echo "note: the simulator lock stayed taken for 300 s; going on without it"
start_fake() {
  "$FAKE" -i 127.0.0.1 -s FLEXVITOOL "$@" >"$T/fake.out" 2>&1 &
  SIM_PID=$!
  for _ in $(seq 1 50); do
    "$FLEXVI" capture --list --json 2>/dev/null | grep -q Aravis-Fake-FLEXVITOOL && return 0
    sleep 0.2
  done
  return 1
}
stop_fake() { kill "$SIM_PID" 2>/dev/null; wait "$SIM_PID" 2>/dev/null; SIM_PID=""; }
if [ -z "$FAKE" ]; then
  echo "note: arv-fake-gv-camera-0.8 (aravis-tools) is not installed: its cases are not run"
elif start_fake; then
  "$FLEXVI" capture --camera Aravis-Fake-FLEXVITOOL --count 3 --out "$T/ramp" --pixel-format Mono8 >/dev/null 2>&1 \
    || bad "capture from arv-fake-gv-camera-0.8 failed"
  python3 - "$T/ramp" <<'PY' && ok || bad "capture from arv-fake-gv-camera-0.8: frames"
import json, os, sys
s = json.load(open(os.path.join(sys.argv[1], "capture.json")))
ids = [f["frame_id"] for f in s["frames"]]
assert len(ids) == 3 and all(b in (a + 1, 1) for a, b in zip(ids, ids[1:])), ids
assert s["settings"]["width"] == 512 and s["camera"]["serial"] == "FLEXVITOOL", s
PY
  stop_fake
  if start_fake --gvsp-lost-ratio 1000; then
    expect_error "every packet lost" "$T/lost" "sent no frame within 500 ms of trigger 1" \
      "$FLEXVI" capture --camera Aravis-Fake-FLEXVITOOL --count 2 --out "$T/lost" --timeout 500
  else
    bad "arv-fake-gv-camera-0.8 --gvsp-lost-ratio 1000 was not found"
  fi
  stop_fake
else
  bad "arv-fake-gv-camera-0.8 -i 127.0.0.1 started but was not found: $(cat "$T/fake.out")"
fi

exec 9>&-
echo "capture_test: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
