#!/usr/bin/env python3
"""docs/tour.md from Python: the same calls as the tour's commands, on ../shared/data, each
figure printed beside the one the tour quotes. With matplotlib installed
(python3-matplotlib) it draws the tour's figures into the output folder.

    python3 examples/tour.py [--data ../shared/data] [--out tour-out] [--quick]

--quick runs the true-intrinsics experiment with 200 subsets instead of 1000 and skips the
repeatability experiment (minutes less).
"""
import argparse
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "build", "python"))  # a build without setup.sh's .pth
import numpy as np  # noqa: E402

import flexvi  # noqa: E402

PATTERN = "chessboard:9x7:20"


def line(what, ours, tour):
    print(f"  {what:<44} {ours:<28} (tour: {tour})")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default=os.path.join(HERE, "..", "..", "shared", "data"))
    ap.add_argument("--out", default="tour-out")
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    stereo_dir = os.path.join(a.data, "stereo-chessboard-9x7")
    poses = os.path.join(a.data, "handeye", "srm-2013-11-14-1210.json")
    if not os.path.isdir(stereo_dir):
        sys.exit(f"tour.py: no real captures in {a.data} (give --data)")
    os.makedirs(a.out, exist_ok=True)
    cam1 = os.path.join(stereo_dir, "cam1_*.jpg")
    cam2 = os.path.join(stereo_dir, "cam2_*.jpg")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        plt = None
        print("(matplotlib not installed: no figures)")

    def progress(stage, done, total):
        if done == total:
            print(f"    {stage} {done}/{total}", file=sys.stderr)

    t0 = time.time()
    print("Detections")
    dets = flexvi.detect(cam1, PATTERN, progress=progress)
    line("camera 1 images with the target", f"{sum(d.found for d in dets)} of {len(dets)}", "119 of 120")

    print("One camera, as OpenCV would")
    c = flexvi.calibrate_camera(cam1, PATTERN, opencv_compatible=True)
    k = c.camera.params
    line("RMS px", f"{c.rms:.3f}", "0.196")
    line("fx fy cx cy", f"{k['fx']:.1f} {k['fy']:.1f} {k['cx']:.1f} {k['cy']:.1f}", "2598.1 2594.1 701.4 602.6")

    print("One camera, with the board's bow (the default)")
    c = flexvi.calibrate_camera(cam1, PATTERN)
    k = c.camera.params
    line("RMS px", f"{c.rms:.3f}", "0.155")
    line("fx fy cx cy", f"{k['fx']:.1f} {k['fy']:.1f} {k['cx']:.1f} {k['cy']:.1f}", "2621.3 2616.7 716.0 568.4")
    line("bow w0 w1 mm", f"{c.board_warp[0]:.3f} {c.board_warp[1]:.3f}", "-0.208 -0.055")
    line("corners rejected", f"{len(c.rejected_corners)} of {c.points_used + len(c.rejected_corners)}", "107 of 7497")
    flexvi.write_camera(os.path.join(a.out, "cam1.yaml"), c)

    print("The stereo rig")
    s = flexvi.calibrate_stereo(cam1, cam2, PATTERN, progress=progress)
    rejected = sum(not p["used"] for p in s.pairs)
    line("pairs rejected", f"{rejected} of {len(s.pairs)}", "42 of 119")
    line("baseline mm", f"{s.baseline:.1f}", "53.1")
    line("focal scale of the metric depth step", f"{s.focal_scale:.4f}", "1.0031")
    flexvi.write_stereo(os.path.join(a.out, "stereo.yaml"), s)
    check = flexvi.check_stereo(s, os.path.join(stereo_dir, "cam1_2*.jpg"), os.path.join(stereo_dir, "cam2_2*.jpg"),
                                PATTERN)
    line("check on cam*_2*: neighbour bias, MAE mm", f"{check['mean_error']:+.4f} {check['mean_abs_error']:.4f}",
         "see tour.md (split differs)")

    print("Hand-eye")
    he = flexvi.calibrate_handeye(poses=poses)
    line("Var_sum of T_base_target mm^2", f"{he.translation_variance_sum:.3f}", "0.749")
    sd = he.std_dev
    line("std dev mm", " ".join(f"{v:.2f}" for v in sd["translation"]), "0.33 0.53 0.35")
    line("std dev deg", " ".join(f"{v:.3f}" for v in sd["rotation_deg"]), "0.025 0.021 0.011")
    park = flexvi.calibrate_handeye(poses=poses, method="park")
    tsai = flexvi.calibrate_handeye(poses=poses, method="tsai")
    line("Park, Tsai (ours) Var_sum", f"{park.translation_variance_sum:.2f} {tsai.translation_variance_sum:.2f}",
         "0.80 0.80")

    print("True intrinsics by distribution fitting")
    runs = 200 if a.quick else 1000
    ti = flexvi.true_intrinsics(cam1, PATTERN, runs=runs, size=12, progress=progress)
    f = ti["fits"]
    line(f"runs kept of {runs}", f"{ti['runs_kept']}", "940 of 1000")
    line("fitted means fx fy cx cy", " ".join(f"{f[n]['mean']:.1f}" for n in ("fx", "fy", "cx", "cy")),
         "2599.2 2595.3 702.5 602.9")
    line("spread of fx, 12-image subsets px", f"{f['fx']['std']:.1f}", "10.7")
    if plt:
        kept = ti["runs"]["kept"]
        for name in ("fx", "cy"):
            plt.figure()
            plt.hist(ti["runs"][name][kept], bins=40)
            plt.xlabel(f"{name} (px)")
            plt.title(f"{name}: {ti['runs_kept']} subsets of 12 images")
            plt.savefig(os.path.join(a.out, f"true_intrinsics_hist_{name}.png"))
            plt.close()

    print("Hand-eye outlier elimination by precision assessment")
    heo = flexvi.handeye_outliers(poses=poses, reject_poses=True)
    line("Var_sum before, after mm^2", f"{heo['var_sum_before']:.3f} {heo['var_sum_after']:.3f}", "0.801 0.768")
    line("threshold mm, movements kept", f"{heo['optimal_threshold']:.2f} {heo['movements_kept']}", "1.21 83")
    if plt:
        sw = heo["sweep"]
        ok = sw["skipped"] == 0
        plt.figure()
        plt.plot(sw["threshold"][ok], sw["var_sum"][ok], label="after elimination")
        plt.axhline(heo["var_sum_before"], color="grey", label="before (all movements)")
        plt.xlabel("threshold d_max (mm)")
        plt.ylabel("Var_sum (mm^2)")
        plt.legend()
        plt.savefig(os.path.join(a.out, "handeye_var_sum_vs_threshold.png"))
        plt.close()

    if not a.quick:
        print("Repeatability-oriented stereo calibration")
        sr = flexvi.stereo_repeatability(cam1, cam2, PATTERN, runs=10, subsets=50, subset_size=20, progress=progress)
        fv = sr["F_variance"]
        line("F23 variance repeatable, plain", f"{fv['repeatable'][5]:.1e} {fv['plain'][5]:.1e}", "1.2e-7 2.9e-7")
        tv = sr["T_variance"]
        line("T1 variance repeatable, plain mm^2", f"{tv['repeatable'][0]:.3f} {tv['plain'][0]:.3f}", "0.008 0.033")
        if plt:
            plt.figure()
            x = np.arange(1, 9)
            plt.semilogy(x, fv["repeatable"][:8], "o-", label="repeatable")
            plt.semilogy(x, fv["plain"][:8], "s-", label="plain")
            plt.xlabel("element of F (row-major, 1..8)")
            plt.ylabel("variance")
            plt.legend()
            plt.savefig(os.path.join(a.out, "stereo_F_variance.png"))
            plt.close()
    print(f"done in {time.time() - t0:.0f} s; files in {a.out}/")


if __name__ == "__main__":
    main()
