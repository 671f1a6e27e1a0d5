#!/usr/bin/env python3
"""Every command line of README.md's "Command line" block, run as documented (issue 23: the
README's `flexvi triangulate --stereo stereo.yaml --points pixels.csv` failed with
"--pattern is required").

Each line is run as written with its [optional] parts left out, in a folder that holds what
the lines name: shots/cam1_NNN.jpg and shots/cam2_NNN.jpg (16 real pairs from
../shared/data), shots/*.png with robot.json (rendered with the calibrated camera.yaml,
robot poses made for a known X), fixture.png, pixels.csv (corner pairs of one image pair),
poses.json, A.yaml and B.yaml, RESULT.json. `...` (the image options of rectify and check
stereo) stands for the stereo images. Not run: `flexvi serve` (a server; serve_test.py) and
`flexvi capture` (cameras; capture_test.sh). Each must exit 0 with its outputs written;
some outputs are checked further (the triangulated CSV read by csv and numpy, the board's
dpi).

Run: python3 apps/flexvi/readme_cli_test.py build/bin/flexvi ../shared/data
Exit code 77 (skipped) without the real captures.
"""
import csv
import glob
import io
import json
import math
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile

FLEXVI = os.path.abspath(sys.argv[1])
SHARED = sys.argv[2] if len(sys.argv) > 2 else ""
README = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "README.md")
DATA = os.path.join(SHARED, "stereo-chessboard-9x7")
SKIPPED = {"serve": "a server: serve_test.py runs it", "capture": "needs cameras: capture_test.sh runs it"}

failures = []


def fail(what):
    failures.append(what)
    print("FAIL: " + what)


def readme_commands():
    """The command lines of the README's Command line block, continuation lines joined."""
    text = open(README).read()
    block = text.split("## Command line", 1)[1].split("```sh\n", 1)[1].split("```", 1)[0]
    commands = []
    for line in block.splitlines():
        if line.startswith("flexvi "):
            commands.append(line)
        elif line.startswith("    ") and commands:
            commands[-1] += " " + line.strip()
    return commands


def as_documented(line):
    """The line without its comment and [optional] parts, `...` as the stereo images."""
    line = re.sub(r"\s{2,}#.*$", "", line)
    while re.search(r"\[[^\[\]]*\]", line):
        line = re.sub(r"\s*\[[^\[\]]*\]", "", line)
    line = line.replace("--left ...", "--left 'shots/cam1_*.jpg'").replace("--right ...", "--right 'shots/cam2_*.jpg'")
    return shlex.split(line)


def run(args, cwd, stdout=None):
    return subprocess.run([FLEXVI] + args, cwd=cwd, stdout=stdout or subprocess.PIPE, stderr=subprocess.PIPE,
                          text=True, timeout=900)


def mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def inv(t):
    r = [[t[j][i] for j in range(3)] for i in range(3)]
    p = [-sum(r[i][k] * t[k][3] for k in range(3)) for i in range(3)]
    return [r[0] + [p[0]], r[1] + [p[1]], r[2] + [p[2]], [0, 0, 0, 1]]


def prepare(args, w):
    """The inputs a command names that the lines before it did not write."""
    if "shots/*.png" in args and not os.path.exists(os.path.join(w, "robot.json")):
        # Rendered with the camera the README's first line calibrated, robot poses for a known X.
        r = run(["synth", "camera", "--out", "synth_he", "--camera", "camera.yaml", "--views", "10", "--seed", "4"], w)
        assert r.returncode == 0, r.stderr
        gt = json.load(open(os.path.join(w, "synth_he", "ground_truth.json")))
        c, s = math.cos(0.4), math.sin(0.4)
        X = [[c, -s, 0, 30], [s, c, 0, -60], [0, 0, 1, 110], [0, 0, 0, 1]]
        C = [[1, 0, 0, 800], [0, -1, 0, 200], [0, 0, -1, -100], [0, 0, 0, 1]]
        poses = [{"T_base_flange": mul(mul(C, inv(v["T_camera_target"])), inv(X))} for v in gt["views"]]
        json.dump({"units": "mm", "poses": poses}, open(os.path.join(w, "robot.json"), "w"))
        for f in sorted(glob.glob(os.path.join(w, "synth_he", "*.png"))):
            shutil.copy(f, os.path.join(w, "shots"))
    if "fixture.png" in args and not os.path.exists(os.path.join(w, "fixture.png")):
        r = run(["synth", "camera", "--out", "synth_fx", "--camera", "camera.yaml", "--views", "1", "--seed", "5"], w)
        assert r.returncode == 0, r.stderr
        shutil.copy(os.path.join(w, "synth_fx", "img_000.png"), os.path.join(w, "fixture.png"))
    if "pixels.csv" in args:
        # The corners of one pair both cameras found (detections.json of the detect line).
        # A symmetric board may be numbered from either end: the right corners in the order
        # whose disparities vary least (a board seen by both cameras shifts nearly as one).
        d = json.load(open(os.path.join(w, "detections.json")))
        found = {os.path.basename(v["file"]): v for v in d["images"] if v.get("found")}

        def spread(left, right):
            ds = [(q[0] - p[0], q[1] - p[1]) for p, q in zip(left, right)]
            mx, my = sum(x for x, _ in ds) / len(ds), sum(y for _, y in ds) / len(ds)
            return sum((x - mx) ** 2 + (y - my) ** 2 for x, y in ds)

        for name, v in sorted(found.items()):
            other = name.replace("cam1_", "cam2_")
            if name.startswith("cam1_") and other in found:
                right = found[other]["points"]
                if spread(v["points"], right[::-1]) < spread(v["points"], right):
                    right = right[::-1]
                rows = ["xl,yl,xr,yr"] + ["%.4f,%.4f,%.4f,%.4f" % (p[0], p[1], q[0], q[1])
                                          for p, q in zip(v["points"], right)]
                open(os.path.join(w, "pixels.csv"), "w").write("\n".join(rows) + "\n")
                break
    if "poses.json" in args and args[-1] != "poses.json" and not os.path.exists(os.path.join(w, "poses.json")):
        assert run(["synth", "handeye", "-o", "poses.json"], w).returncode == 0
    if args[:2] == ["compare", "camera"]:
        for f in ("A.yaml", "B.yaml"):
            shutil.copy(os.path.join(w, "camera.yaml"), os.path.join(w, f))
    if args[:2] == ["compare", "stereo"]:
        for f in ("A.yaml", "B.yaml"):
            shutil.copy(os.path.join(w, "stereo.yaml"), os.path.join(w, f))
    if "RESULT.json" in args and not os.path.exists(os.path.join(w, "RESULT.json")):
        with open(os.path.join(w, "RESULT.json"), "w") as out:
            r = run(["calibrate", "camera", "--images", "shots/cam1_*.jpg", "--pattern", "chessboard:9x7:20",
                     "-o", "result_cam.yaml", "--std-dev-method", "covariance", "--json"], w, stdout=out)
        assert r.returncode == 0, r.stderr


def check_outputs(args, r, w):
    """The outputs a command was asked for exist; some are read as a user would."""
    for flag in ("-o", "--out", "--out-dir"):
        if flag in args:
            path = os.path.join(w, args[args.index(flag) + 1])
            if not os.path.exists(path) or (os.path.isdir(path) and not os.listdir(path)):
                fail("%s: no %s" % (" ".join(args), path))
    if args[0] == "triangulate":
        # A plain header row: python's csv and numpy read it as is.
        rows = list(csv.reader(io.StringIO(r.stdout)))
        if rows[0] != ["x_mm", "y_mm", "z_mm", "epipolar_px"] or any(len(row) != 4 for row in rows):
            fail("triangulate CSV: %r" % rows[:2])
        try:
            import numpy
            a = numpy.genfromtxt(io.StringIO(r.stdout), delimiter=",", names=True)
            if a.dtype.names != ("x_mm", "y_mm", "z_mm", "epipolar_px") or len(a) != 63:
                fail("numpy reads the triangulate CSV as %r, %d rows" % (a.dtype.names, len(a)))
            elif not (a["z_mm"] > 300).all() or not (a["epipolar_px"] < 2).all():
                fail("triangulated points off: z %s, epipolar %s" % (a["z_mm"].min(), a["epipolar_px"].max()))
        except ImportError:
            pass
    if args[0] == "board" and args[args.index("-o") + 1].endswith(".png"):
        png = open(os.path.join(w, args[args.index("-o") + 1]), "rb").read()
        i = png.find(b"pHYs")
        dpi = 300 if "--dpi" not in args else float(args[args.index("--dpi") + 1])
        if i < 0 or abs(int.from_bytes(png[i + 4:i + 8], "big") * 0.0254 - dpi) > 0.01 or png[i + 12] != 1:
            fail("%s: the PNG does not carry its %g dpi" % (" ".join(args), dpi))


def main():
    if not os.path.isdir(DATA):
        print("no %s: skipped" % DATA)
        return 77
    w = tempfile.mkdtemp()
    try:
        os.mkdir(os.path.join(w, "shots"))
        lefts = sorted(glob.glob(os.path.join(DATA, "cam1_*.jpg")))[:16]
        for f in lefts:
            shutil.copy(f, os.path.join(w, "shots"))
            shutil.copy(f.replace("cam1_", "cam2_"), os.path.join(w, "shots"))
        commands = readme_commands()
        assert len(commands) >= 20, commands
        for line in commands:
            args = as_documented(line)[1:]
            if args[0] in SKIPPED:
                print("not run: %s (%s)" % (line, SKIPPED[args[0]]))
                continue
            prepare(args, w)
            r = run(args, w)
            if r.returncode != 0:
                fail("README: %s\n  as run: flexvi %s\n  exit %d: %s" % (line, shlex.join(args), r.returncode,
                                                                      r.stderr.strip().splitlines()[-1:]))
                continue
            check_outputs(args, r, w)
            print("ok: flexvi " + shlex.join(args))
    finally:
        shutil.rmtree(w, ignore_errors=True)
    print("%d README commands failed" % len(failures) if failures else "every README command ran as documented")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
