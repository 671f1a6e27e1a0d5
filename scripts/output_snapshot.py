#!/usr/bin/env python3
"""Every JSON output of docs/tour.md and of the real-data command-line checks, stored as files,
so that a change which must not move any result (issue 22: the operations layer) can be
checked before and after.

  python3 scripts/output_snapshot.py build/bin/flexvi OUT_DIR [--data ../shared/data]
  python3 scripts/output_snapshot.py --compare A_DIR B_DIR [--rel-tol 0]

The first form runs the commands of docs/tour.md on ../shared/data (with --json, a fixed
--seed, the tour's settings; --bootstrap-samples N to run faster), the real-data commands of apps/flexvi/cli_test.sh and
report_browser_test.sh, `locate` and `validate camera` as README.md lists them, and the
README's first command (`flexvi demo`, whose result is its stdout text), and writes one file
per output: NAME.json (a --json stdout, a detections file or an experiment's summary.json),
triangulate's CSV as NAME.json ({"header", "rows"}), the demo's stdout as demo.txt. Paths in
the outputs are written as <data> and <work>, so that two snapshots compare whatever folder
they ran in. A command that fails leaves NAME.failed.json (its exit code and last stderr
line) and makes the run exit 1. With --reports, each calibrate, compare and experiment
command also writes its HTML report, stored as NAME.html (compared as text: give --reports to
both snapshots or neither). _runs.json records each command and its time (not compared).
Without the real data it says so, runs the synthetic part only and exits 77.

The second form compares two snapshots file by file: files only in one, keys added and
removed, numbers that differ by more than --rel-tol (relative; 0 = exactly equal), strings
and types that changed (text files line by line, exactly); exit 1 when anything differs, 0 when they are the same.
"""
import argparse
import csv
import glob
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

PATTERN = "chessboard:9x7:20"
RUNS_FILE = "_runs.json"
REPORTING = ("calibrate", "compare", "experiment")  # the subcommands that take --report


def commands(data, work, samples, seed):
    """(name, argv, output) for every snapshot; output is "stdout" (JSON on stdout), a path
    (a JSON file the command writes), ("csv", path-less stdout CSV) or "text"."""
    d = os.path.join(data, "stereo-chessboard-9x7")
    poses = os.path.join(data, "handeye", "srm-2013-11-14-1210.json")
    cam1, cam2 = os.path.join(d, "cam1_*.jpg"), os.path.join(d, "cam2_*.jpg")
    w = lambda name: os.path.join(work, name)  # noqa: E731
    cache = ["--cache", w("cache")]
    boot = (["--bootstrap-samples", str(samples)] if samples else []) + ["--seed", str(seed)]
    pattern = ["--pattern", PATTERN]
    left_right = ["--left", cam1, "--right", cam2]
    return [
        # docs/tour.md, in its order.
        ("tour_detect_cam1", ["detect", "--images", cam1, *pattern, "-o", w("cam1_detect.json"), *cache],
         w("cam1_detect.json")),
        ("tour_camera_opencv", ["calibrate", "camera", "--images", cam1, *pattern, "-o", w("cam1_opencv.yaml"),
                                "--opencv-compatible", "--json", *boot, *cache], "stdout"),
        ("tour_camera", ["calibrate", "camera", "--images", cam1, *pattern, "-o", w("cam1.yaml"),
                         "--ros", w("cam1_ros.yaml"), "--json", *boot, *cache], "stdout"),
        ("tour_camera_uncertainty_2000", ["calibrate", "camera", "--images", cam1, *pattern, "-o", w("cam1_u.yaml"),
                                          "--uncertainty-distance", "2000", "--json", *boot, *cache], "stdout"),
        ("tour_camera_half_a", ["calibrate", "camera", "--images", w("half_a.txt"), *pattern, "-o", w("cam_a.yaml"),
                                "--json", *boot, *cache], "stdout"),
        ("tour_camera_half_b", ["calibrate", "camera", "--images", w("half_b.txt"), *pattern, "-o", w("cam_b.yaml"),
                                "--json", *boot, *cache], "stdout"),
        ("tour_compare_halves", ["compare", "camera", w("cam_a.yaml"), w("cam_b.yaml"), "--json"], "stdout"),
        ("tour_stereo", ["calibrate", "stereo", *left_right, *pattern, "-o", w("stereo.yaml"),
                         "--ros-left", w("left.yaml"), "--ros-right", w("right.yaml"), "--json", *boot, *cache],
         "stdout"),
        ("tour_check_stereo", ["check", "stereo", "--stereo", w("stereo.yaml"), "--left", os.path.join(d, "cam1_2*.jpg"),
                               "--right", os.path.join(d, "cam2_2*.jpg"), *pattern, "--json", *cache], "stdout"),
        ("tour_handeye", ["calibrate", "handeye", "--poses", poses, "-o", w("handeye.yaml"), "--json",
                          "--seed", str(seed)], "stdout"),
        ("tour_true_intrinsics", ["experiment", "true-intrinsics", "--images", cam1, *pattern, "--out", w("ti"),
                                  "--runs", "1000", "--size", "12", "--sizes", "8,12,20,40", "--seed", str(seed),
                                  *cache], w("ti/summary.json")),
        ("tour_handeye_outliers", ["experiment", "handeye-outliers", "--poses", poses, "--out", w("heo"),
                                   "--seed", str(seed)], w("heo/summary.json")),
        ("tour_handeye_outliers_reject_poses", ["experiment", "handeye-outliers", "--poses", poses, "--out",
                                                w("heo_reject"), "--reject-poses", "--seed", str(seed)],
         w("heo_reject/summary.json")),
        ("tour_stereo_repeatability", ["experiment", "stereo-repeatability", *left_right, *pattern, "--out", w("srep"),
                                       "--runs", "10", "--subsets", "50", "--subset-size", "20", "--seed", str(seed),
                                       *cache], w("srep/summary.json")),
        ("tour_stereo_repeatable", ["calibrate", "stereo", *left_right, *pattern, "--repeatable",
                                    "-o", w("stereo_rep.yaml"), "--json", *boot, *cache], "stdout"),
        # apps/flexvi/cli_test.sh's real-data block (its first stereo and check stereo are the tour's).
        ("cli_stereo_plain", ["calibrate", "stereo", *pattern, *left_right, "-o", w("stereo_plain.yaml"),
                              "--no-metric-scale", "--opencv-corners", "--std-dev-method", "covariance", "--json",
                              *cache], "stdout"),
        ("cli_stereo_repeatability", ["experiment", "stereo-repeatability", *pattern, *left_right, "--out",
                                      w("srep_cli"), "--runs", "2", "--subsets", "5", "--subset-size", "15",
                                      "--seed", str(seed), *cache], w("srep_cli/summary.json")),
        ("cli_triangulate", ["triangulate", *pattern, "--stereo", w("stereo.yaml"), "--left",
                             os.path.join(d, "cam1_014.jpg"), "--right", os.path.join(d, "cam2_014.jpg"), *cache],
         "csv"),
        ("cli_camera_cam1_0", ["calibrate", "camera", *pattern, "--images", os.path.join(d, "cam1_0*.jpg"),
                               "-o", w("real.yaml"), "--json", *boot, *cache], "stdout"),
        ("cli_camera_both_cameras", ["calibrate", "camera", *pattern, "--images", os.path.join(d, "cam[12]_0[0-4]*.jpg"),
                                     "-o", w("both.yaml"), "--json", *boot, *cache], "stdout"),
        # apps/flexvi/report_browser_test.sh's real-data block (its calibrations are the tour's).
        ("browser_compare_stereo", ["compare", "stereo", w("stereo.yaml"), w("stereo.yaml"), "--json"], "stdout"),
        ("browser_stereo_repeatability", ["experiment", "stereo-repeatability", "--left",
                                          os.path.join(d, "cam1_0[0-3]*.jpg"), "--right",
                                          os.path.join(d, "cam2_0[0-3]*.jpg"), *pattern, "--runs", "3", "--subsets",
                                          "3", "--subset-size", "6", "--out", w("sr"), "--seed", str(seed), *cache],
         w("sr/summary.json")),
        # README.md's command lines with JSON that the above leave out (readme_cli_test.py).
        ("readme_locate", ["locate", "--camera", w("cam1.yaml"), "--images", os.path.join(d, "cam1_014.jpg"),
                           *pattern, "--json", *cache], "stdout"),
        ("readme_validate_camera", ["validate", "camera", "--images", cam1, *pattern, "--split", "interleaved",
                                    "--runs", "20", "--seed", str(seed), "--json", *cache], "stdout"),
    ]


def synthetic_commands(work, seed):
    # README.md's first command; it prints a text summary (no --json).
    return [("demo", ["demo", "--out", os.path.join(work, "demo"), "--seed", str(seed)], "text")]


def fail(message):
    """Bad input: one line saying what is wrong, exit code 2 (as flexvi's own)."""
    print(f"output_snapshot: error: {message}", file=sys.stderr)
    sys.exit(2)


def normalised(value, replacements):
    """The value with the run's folders written as placeholders, in every string."""
    if isinstance(value, str):
        for old, new in replacements:
            value = value.replace(old, new)
        return value
    if isinstance(value, list):
        return [normalised(v, replacements) for v in value]
    if isinstance(value, dict):
        return {normalised(k, replacements): normalised(v, replacements) for k, v in value.items()}
    return value


def csv_as_json(text):
    rows = list(csv.reader(text.splitlines()))
    as_number = lambda s: float(s) if s.strip() else None  # noqa: E731
    return {"header": rows[0], "rows": [[as_number(x) for x in r] for r in rows[1:]]} if rows else {}


def write_json(path, value):
    with open(path, "w") as f:
        json.dump(value, f, indent=1)
        f.write("\n")


def snapshot(args):
    flexvi = os.path.abspath(args.flexvi)
    if not os.access(flexvi, os.X_OK):
        fail(f"{args.flexvi} is not an executable flexvi: build it first")
    out = os.path.abspath(args.out_dir)
    if os.path.isdir(out) and os.listdir(out):
        fail(f"{out} is not empty: give a new or empty folder")
    os.makedirs(out, exist_ok=True)
    data = os.path.abspath(args.data)
    have_data = os.path.isdir(os.path.join(data, "stereo-chessboard-9x7")) and os.path.isdir(
        os.path.join(data, "handeye"))
    work = tempfile.mkdtemp(prefix="flexvi_snapshot_")
    replacements = [(work, "<work>"), (data, "<data>")]
    todo = synthetic_commands(work, args.seed)
    if have_data:
        images = sorted(glob.glob(os.path.join(data, "stereo-chessboard-9x7", "cam1_*.jpg")))
        # The tour's halves: awk 'NR % 2 == 1' and 'NR % 2 == 0' of ls.
        with open(os.path.join(work, "half_a.txt"), "w") as f:
            f.write("".join(p + "\n" for p in images[0::2]))
        with open(os.path.join(work, "half_b.txt"), "w") as f:
            f.write("".join(p + "\n" for p in images[1::2]))
        todo += commands(data, work, args.bootstrap_samples, args.seed)
    else:
        print(f"SKIP: {data} has no stereo-chessboard-9x7/ and handeye/ (../shared/data/README.md): "
              "the real-data outputs are not written, only the synthetic one")
    if args.only:
        wanted = set(args.only.split(","))
        todo = [c for c in todo if c[0] in wanted]
    runs, failed, start = [], [], time.monotonic()
    try:
        for name, argv, output in todo:
            report = os.path.join(work, name + ".html") if args.reports and argv[0] in REPORTING else None
            if report:
                argv = [*argv, "--report", report]
            t0 = time.monotonic()
            proc = subprocess.run([flexvi, *argv], cwd=work, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                  text=True)
            seconds = time.monotonic() - t0
            runs.append({"name": name, "argv": normalised(["flexvi", *argv], replacements),
                         "exit_code": proc.returncode, "seconds": round(seconds, 2)})
            print(f"{name}: exit {proc.returncode}, {seconds:.1f} s", flush=True)
            if proc.returncode != 0:
                last = (proc.stderr.strip().splitlines() or [""])[-1]
                write_json(os.path.join(out, name + ".failed.json"),
                           {"exit_code": proc.returncode, "stderr_last_line": normalised(last, replacements)})
                failed.append(name)
                continue
            if report:
                with open(report) as f, open(os.path.join(out, name + ".html"), "w") as g:
                    g.write(normalised(f.read(), replacements))
            if output == "text":
                with open(os.path.join(out, name + ".txt"), "w") as f:
                    f.write(normalised(proc.stdout, replacements))
                continue
            if output == "stdout":
                value = json.loads(proc.stdout)
            elif output == "csv":
                value = csv_as_json(proc.stdout)
            else:
                with open(output) as f:
                    value = json.load(f)
            write_json(os.path.join(out, name + ".json"), normalised(value, replacements))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    total = time.monotonic() - start
    write_json(os.path.join(out, RUNS_FILE), {"flexvi": flexvi, "total_seconds": round(total, 1), "runs": runs})
    print(f"{len(runs) - len(failed)} outputs written to {out} in {total:.0f} s"
          + (f"; failed: {', '.join(failed)}" if failed else ""))
    if failed:
        return 1
    return 0 if have_data else 77


def is_number(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def numbers_differ(a, b, rel_tol):
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return False
    if rel_tol == 0:
        return a != b
    return abs(a - b) > rel_tol * max(abs(a), abs(b))


def json_differences(a, b, path, rel_tol, found):
    """Appends (kind, path, detail) for each difference of b from a."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in a:
            if k not in b:
                found.append(("removed", f"{path}/{k}", ""))
        for k in b:
            if k not in a:
                found.append(("added", f"{path}/{k}", ""))
            else:
                json_differences(a[k], b[k], f"{path}/{k}", rel_tol, found)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            found.append(("length", path, f"{len(a)} -> {len(b)} items"))
        for i, (x, y) in enumerate(zip(a, b)):
            json_differences(x, y, f"{path}[{i}]", rel_tol, found)
    elif is_number(a) and is_number(b):
        if numbers_differ(a, b, rel_tol):
            rel = abs(a - b) / max(abs(a), abs(b)) if max(abs(a), abs(b)) > 0 else 0.0
            found.append(("number", path, f"{a!r} -> {b!r} (relative {rel:.3g})"))
    elif type(a) is not type(b):
        found.append(("type", path, f"{type(a).__name__} -> {type(b).__name__}"))
    elif a != b:
        found.append(("value", path, f"{json.dumps(a)[:80]} -> {json.dumps(b)[:80]}"))


def text_differences(a, b):
    la, lb = a.splitlines(), b.splitlines()
    found = []
    for i, (x, y) in enumerate(zip(la, lb)):
        if x != y:
            at = next((k for k, (p, q) in enumerate(zip(x, y)) if p != q), min(len(x), len(y)))
            start = max(0, at - 30)
            found.append(("text", f"line {i + 1} column {at + 1}", f"{x[start:at + 50]!r} -> {y[start:at + 50]!r}"))
    if len(la) != len(lb):
        found.append(("length", "lines", f"{len(la)} -> {len(lb)}"))
    return found


def compare(a_dir, b_dir, rel_tol, shown):
    def outputs(d):
        if not os.path.isdir(d):
            fail(f"{d} is not a folder of snapshot outputs")
        return {f for f in os.listdir(d) if not f.startswith("_") and f.endswith((".json", ".txt", ".html"))}

    a_files, b_files = outputs(a_dir), outputs(b_dir)
    a_reports, b_reports = ({f for f in files if f.endswith(".html")} for files in (a_files, b_files))
    if bool(a_reports) != bool(b_reports):
        print(f"reports: only {a_dir if a_reports else b_dir} has them (--reports): not compared")
        a_files, b_files = a_files - a_reports, b_files - b_reports
    differing = 0
    for name in sorted(a_files | b_files):
        if name not in b_files or name not in a_files:
            print(f"{name}: only in {a_dir if name in a_files else b_dir}")
            differing += 1
            continue
        with open(os.path.join(a_dir, name)) as fa, open(os.path.join(b_dir, name)) as fb:
            if name.endswith(".json"):
                found = []
                json_differences(json.load(fa), json.load(fb), "", rel_tol, found)
            else:
                found = text_differences(fa.read(), fb.read())
        if not found:
            print(f"{name}: same")
            continue
        differing += 1
        kinds = {}
        for kind, _, _ in found:
            kinds[kind] = kinds.get(kind, 0) + 1
        print(f"{name}: DIFFERENT ({', '.join(f'{n} {k}' for k, n in sorted(kinds.items()))})")
        for kind, path, detail in found[:shown]:
            print(f"  {kind} {path} {detail}".rstrip())
        if len(found) > shown:
            print(f"  ... and {len(found) - shown} more")
    total = len(a_files | b_files)
    tolerance = "exactly" if rel_tol == 0 else f"within relative {rel_tol:g}"
    print(f"{total - differing} of {total} outputs the same ({tolerance}); {differing} different")
    return 1 if differing else 0


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("flexvi", nargs="?", help="the flexvi binary (build/bin/flexvi)")
    p.add_argument("out_dir", nargs="?", help="new or empty folder for the outputs")
    p.add_argument("--compare", nargs=2, metavar=("A", "B"), help="compare two snapshot folders instead")
    p.add_argument("--rel-tol", type=float, default=0.0, help="relative tolerance of --compare (default 0: exact)")
    p.add_argument("--show", type=int, default=20, help="differences printed per file (default 20)")
    here = os.path.dirname(os.path.abspath(__file__))
    p.add_argument("--data", default=os.path.join(here, "..", "..", "shared", "data"),
                   help="the real data (default ../shared/data beside the repository)")
    p.add_argument("--bootstrap-samples", type=int, help="resamples of the calibrations' bootstrap "
                   "(default: the commands' own, as the tour runs them)")
    p.add_argument("--reports", action="store_true",
                   help="also write the HTML report of every command that takes --report, as NAME.html")
    p.add_argument("--seed", type=int, default=1, help="seed of every command that takes one")
    p.add_argument("--only", help="comma-separated output names to run (default: all)")
    args = p.parse_args()
    if args.compare:
        if args.rel_tol < 0:
            p.error("--rel-tol must be 0 or positive")
        return compare(*args.compare, args.rel_tol, args.show)
    if not args.flexvi or not args.out_dir:
        p.error("give FLEXVI OUT_DIR to take a snapshot, or --compare A B")
    return snapshot(args)


if __name__ == "__main__":
    sys.exit(main())
