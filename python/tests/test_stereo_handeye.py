"""calibrate_stereo, triangulate, rectify, calibrate_handeye and the experiments: the
synthetic truth, the command line's numbers on the same data, files."""
import json
import os

import numpy as np
import pytest

import flexvi
from conftest import HANDEYE_POSES, PATTERN, STEREO, cli_json, require_real_data, run_cli


def rotation(rv):
    rv = np.asarray(rv, float)
    a = np.linalg.norm(rv)
    if a == 0:
        return np.eye(3)
    k = rv / a
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K


def angle_deg(Ra, Rb):
    c = (np.trace(Ra.T @ Rb) - 1) / 2
    return np.degrees(np.arccos(np.clip(c, -1, 1)))


# A rig of two example cameras 120 mm apart, the board seen from 20 poses.
R_TRUE = rotation([0.01, 0.04, -0.005])
T_TRUE = np.array([-120.0, 1.5, 2.0])


def stereo_arrays(noise=0.1, n=20, seed=7):
    rng = np.random.default_rng(seed)
    cam = flexvi.example_camera()
    obj = flexvi.Pattern(PATTERN).points()
    centre = obj.mean(axis=0)
    O, L, R, truth = [], [], [], []
    for _ in range(n):
        Rt = rotation(rng.uniform(-0.35, 0.35, 3))
        t = np.array([rng.uniform(-60, 20), rng.uniform(-40, 40), rng.uniform(550, 800)]) - Rt @ centre
        pl = obj @ Rt.T + t
        pr = pl @ R_TRUE.T + T_TRUE
        L.append(cam.project(pl) + rng.normal(0, noise, (len(obj), 2)))
        R.append(cam.project(pr) + rng.normal(0, noise, (len(obj), 2)))
        O.append(obj)
        truth.append(pl)
    return cam, O, L, R, truth


def test_calibrate_stereo_from_arrays_against_the_truth(tmp_path):
    cam, O, L, R, _ = stereo_arrays()
    s = flexvi.calibrate_stereo(object_points=O, left_points=L, right_points=R, image_size=(1360, 1024),
                                pattern=PATTERN, std_dev_method="covariance", no_metric_scale=True)
    assert s.pairs_used == 20 and s.rms < 0.2
    sd = s.std_dev["rig"]
    # The rotation's error as a rotation vector (degrees) against its std devs.
    d = s.R @ R_TRUE.T
    angle = np.arccos(np.clip((np.trace(d) - 1) / 2, -1, 1))
    rv = np.degrees(angle / (2 * np.sin(angle)) * np.array([d[2, 1] - d[1, 2], d[0, 2] - d[2, 0], d[1, 0] - d[0, 1]]))
    assert np.all(np.abs(rv) < 5 * np.asarray(sd["rotation_vector_deg"])), (rv, sd["rotation_vector_deg"])
    assert np.all(np.abs(s.T - T_TRUE) < 5 * np.asarray(sd["T"]) + 1e-3), (s.T, sd["T"])
    assert abs(s.baseline - np.linalg.norm(T_TRUE)) < 5 * sd["baseline"] + 1e-3
    assert abs(s.M1[0, 0] - cam.camera_matrix[0, 0]) < 5 * s.std_dev["M1_D1"]["fx"]
    # F maps undistorted left pixels to right epipolar lines: the right points lie on them
    # to within the pixel noise (0.1 px).
    rig = s.rig
    xl = np.c_[rig.left.unproject(L[0]), np.ones(63)] @ s.M1.T
    xr = np.c_[rig.right.unproject(R[0]), np.ones(63)] @ s.M2.T
    lines = xl @ s.F.T
    dist = np.abs(np.sum(xr * lines, axis=1)) / np.linalg.norm(lines[:, :2], axis=1)
    assert dist.max() < 0.5 and np.sqrt(np.mean(dist ** 2)) < 0.15
    # The stereo YAML reads back as the rig.
    flexvi.write_stereo(tmp_path / "s.yaml", s)
    rig, unit = flexvi.read_stereo(tmp_path / "s.yaml")
    assert unit == "mm"
    np.testing.assert_allclose(rig.R, s.R, atol=1e-9)
    np.testing.assert_allclose(rig.T, s.T, rtol=1e-9)
    flexvi.write_ros_stereo_camera_info(tmp_path / "right.yaml", s, left=False, camera_name="right")
    assert "projection_matrix" in open(tmp_path / "right.yaml").read()


def test_triangulate_and_rectify_against_the_truth(tmp_path):
    cam, O, L, R, truth = stereo_arrays(noise=0.0, n=1)
    rig = flexvi.StereoRig(cam, cam, R_TRUE, T_TRUE)
    pts, epi = flexvi.triangulate(rig, L[0], R[0])
    np.testing.assert_allclose(pts, truth[0], atol=1e-6)
    assert epi.max() < 1e-6
    # Through a pixel pair file, as `flexvi triangulate --points` reads it.
    flexvi.write_point_pairs(tmp_path / "p.csv", L[0], R[0])
    l, r = flexvi.read_point_pairs(tmp_path / "p.csv")
    np.testing.assert_allclose(l, L[0], atol=1e-6)
    rect = flexvi.rectify(rig)
    assert rect["left_map_x"].shape == (1024, 1360)
    # Rectified, corresponding points share a row: P R x of the undistorted rays.
    def rectified(points, Rr, P):
        xy = cam.unproject(points)
        ray = np.c_[xy, np.ones(len(xy))] @ Rr.T
        h = ray @ P[:, :3].T
        return h[:, :2] / h[:, 2:]
    yl = rectified(L[0], rect["R1"], rect["P1"])[:, 1]
    yr = rectified(R[0], rect["R2"], rect["P2"])[:, 1]
    assert np.abs(yl - yr).max() < 1e-6


def test_calibrate_handeye_from_arrays_against_the_truth():
    s = flexvi.synth_handeye(poses=20, seed=3)
    assert s["T_base_flange"].shape == (20, 4, 4)
    he = flexvi.calibrate_handeye(s["T_base_flange"], s["T_camera_target"], bootstrap=100)
    X, truth = he.T_flange_camera, s["T_flange_camera"]
    assert X.shape == (4, 4) and he.T_base_camera is None
    sd = he.std_dev
    err_t = X[:3, 3] - truth[:3, 3]
    assert np.all(np.abs(err_t) < 4 * np.asarray(sd["translation"])), (err_t, sd)
    assert angle_deg(X[:3, :3], truth[:3, :3]) < 4 * np.linalg.norm(sd["rotation_deg"])
    assert he.converged is True and he.method == "refined"
    assert set(he.movements) == {"i", "j", "translation", "rotation_deg"} and len(he.movements["i"]) == 190
    assert he.fixed_per_pose.shape == (20, 4, 4) and he.precision_of == "T_base_target"
    with pytest.raises(flexvi.Error, match=r"\(N, 4, 4\)"):
        flexvi.calibrate_handeye(s["T_base_flange"][:, :3], s["T_camera_target"])
    with pytest.raises(flexvi.Error, match="method"):
        flexvi.calibrate_handeye(s["T_base_flange"], s["T_camera_target"], method="nope")


def test_calibrate_handeye_gives_the_cli_numbers(tmp_path):
    s = flexvi.synth_handeye(poses=15, outliers=2, seed=5)
    flexvi.write_poses(tmp_path / "p.json", s["T_base_flange"], s["T_camera_target"])
    back = flexvi.read_poses(tmp_path / "p.json")
    np.testing.assert_allclose(back["T_camera_target"], s["T_camera_target"], atol=1e-9)
    for args in ([], ["--method", "tsai", "--setup", "eye-to-hand"], ["--outliers", "precision"]):
        cli = cli_json("calibrate", "handeye", "--poses", tmp_path / "p.json", "-o", tmp_path / "h.yaml", "--json",
                       "--bootstrap", 50, *args)
        kw = dict(zip([a.lstrip("-") for a in args[::2]], args[1::2]))
        he = flexvi.calibrate_handeye(poses=tmp_path / "p.json", bootstrap=50, **kw)
        np.testing.assert_allclose(he.X, np.array(cli[he.x_name]), rtol=1e-12, atol=1e-9)
        assert he.translation_variance_sum == pytest.approx(cli["translation_variance_sum"], rel=1e-12)
        np.testing.assert_allclose(he.std_dev["translation"], cli["std_dev"]["translation"], rtol=1e-9)
        assert he.method == cli["method"]
        # The CLI's JSON also carries what its HTML report draws (report_kind, movement_axes).
        for key in ("report_kind", "movement_axes"):
            cli.pop(key, None)
        assert json.loads(he.to_json()) == cli
        assert he.to_yaml() == open(tmp_path / "h.yaml").read()  # no time stamp in it
        f = flexvi.read_handeye(tmp_path / "h.yaml")
        np.testing.assert_allclose(f["X"], he.X, atol=1e-9)
        assert f["setup"] == kw.get("setup", "eye-in-hand")
    assert he.outlier_elimination["var_sum_after"] <= he.outlier_elimination["var_sum_before"]


def test_handeye_from_images_gives_the_truth_and_the_cli_numbers(tmp_path):
    # A camera on the flange looks at a board fixed in the base: board poses V_i in view,
    # a known X and C = T_base_target, and the robot poses G_i = C V_i^-1 X^-1 that make
    # them consistent. The images are rendered; the robot poses go to a file for the CLI.
    cam = flexvi.example_camera()
    obj = flexvi.Pattern(PATTERN).points()
    centre = obj.mean(axis=0)
    X = np.eye(4)
    X[:3, :3], X[:3, 3] = rotation([0.1, -0.2, 1.3]), [30.0, -12.0, 85.0]
    C = np.eye(4)
    C[:3, :3], C[:3, 3] = rotation([3.0, 0.1, 0.2]), [900.0, 150.0, 40.0]
    rng = np.random.default_rng(4)
    G, k = [], 0
    while len(G) < 8:
        Rt = rotation(rng.uniform(-0.4, 0.4, 3))
        t = np.array([rng.uniform(-30, 30), rng.uniform(-30, 30), rng.uniform(600, 750)]) - Rt @ centre
        px = cam.project(obj @ Rt.T + t)
        if px.min() < 30 or px[:, 0].max() > 1330 or px[:, 1].max() > 994:
            continue
        V = np.eye(4)
        V[:3, :3], V[:3, 3] = Rt, t
        flexvi.render_target(V, seed=k + 1, path=tmp_path / f"img_{k:02d}.png")
        G.append(C @ np.linalg.inv(V) @ np.linalg.inv(X))
        k += 1
    G = np.array(G)
    flexvi.write_camera(tmp_path / "cam.yaml", cam)
    json.dump({"units": "mm", "poses": [{"T_base_flange": g.tolist()} for g in G]}, open(tmp_path / "robot.json", "w"))
    images = str(tmp_path / "img_*.png")
    he = flexvi.calibrate_handeye(images=images, camera=cam, robot_poses=G, pattern=PATTERN, bootstrap=30,
                                  no_cache=True)
    assert he.reprojection_rms_px < 0.2  # the detector's error on rendered corners
    assert np.abs(he.X[:3, 3] - X[:3, 3]).max() < 1.0  # mm
    assert angle_deg(he.X[:3, :3], X[:3, :3]) < 0.1
    assert "refined on its corners" in he.std_dev["method"]
    cli = cli_json("calibrate", "handeye", "--images", images, "--camera", tmp_path / "cam.yaml", "--robot-poses",
                   tmp_path / "robot.json", "--pattern", PATTERN, "-o", tmp_path / "h.yaml", "--json",
                   "--bootstrap", 30, "--no-cache")
    np.testing.assert_allclose(he.X, np.array(cli["T_flange_camera"]), rtol=1e-9, atol=1e-7)
    assert he.reprojection_rms_px == pytest.approx(cli["reprojection_rms_px"], rel=1e-9)
    # The robot poses may come from the file too.
    he2 = flexvi.calibrate_handeye(images=images, camera=tmp_path / "cam.yaml", robot_poses=tmp_path / "robot.json",
                                   pattern=PATTERN, bootstrap=0, no_cache=True)
    np.testing.assert_allclose(he2.X, he.X, atol=1e-9)


def test_experiment_handeye_outliers_gives_the_cli_numbers(tmp_path):
    s = flexvi.synth_handeye(poses=14, outliers=2, seed=8)
    flexvi.write_poses(tmp_path / "p.json", s["T_base_flange"], s["T_camera_target"])
    run_cli("experiment", "handeye-outliers", "--poses", tmp_path / "p.json", "--out", tmp_path / "heo")
    cli = json.load(open(tmp_path / "heo" / "summary.json"))
    r = flexvi.handeye_outliers(poses=tmp_path / "p.json")
    assert r["optimal_threshold"] == pytest.approx(cli["optimal_threshold"], rel=1e-12)
    assert r["var_sum_after"] == pytest.approx(cli["var_sum_after"], rel=1e-12)
    assert r["var_sum_before"] == pytest.approx(cli["var_sum_before"], rel=1e-12)
    np.testing.assert_allclose(r["T_flange_camera"], np.array(cli["T_flange_camera"]), rtol=1e-12, atol=1e-9)
    sweep = r["sweep"]
    assert len(sweep["threshold"]) == len(open(tmp_path / "heo" / "sweep.csv").read().splitlines()) - 1
    assert [c["method"] for c in r["comparison"]] == [c["method"] for c in cli["comparison"]]
    # The summary is the CLI's summary.json, key for key (same library code).
    assert set(r["summary"]) == set(cli)
    assert len(r["summary"]["sweep"]) == len(cli["sweep"])
    assert r["summary"]["optimal_threshold"] == pytest.approx(cli["optimal_threshold"], rel=1e-12)
    # The same from arrays.
    r2 = flexvi.handeye_outliers(s["T_base_flange"], s["T_camera_target"])
    assert r2["var_sum_after"] == pytest.approx(r["var_sum_after"], rel=1e-9)


def test_experiment_true_intrinsics_gives_the_cli_numbers(synth_set, tmp_path):
    folder, truth = synth_set
    run_cli("experiment", "true-intrinsics", "--images", folder / "*.png", "--pattern", PATTERN, "--runs", 12,
            "--size", 8, "--out", tmp_path / "ti", "--no-cache")
    cli = json.load(open(tmp_path / "ti" / "summary.json"))
    r = flexvi.true_intrinsics(str(folder / "*.png"), PATTERN, runs=12, size=8, no_cache=True)
    assert len(r["runs"]["fx"]) == 12 and r["runs"]["kept"].dtype == bool
    for name in ("fx", "fy", "cx", "cy", "k1"):
        assert r["fits"][name]["mean"] == pytest.approx(cli["parameters"][name]["mean"], rel=1e-9)
        assert r["fits"][name]["std"] == pytest.approx(cli["parameters"][name]["std"], rel=1e-6)
        assert r["fits"][name]["std_dev_of_mean"] == pytest.approx(cli["parameters"][name]["std_dev_of_mean"], rel=1e-6)
    assert abs(r["fits"]["fx"]["mean"] - truth["intrinsics"]["fx"]) < 10
    assert r["runs_kept"] == cli["runs_kept"]
    # The summary is the command line's summary.json (same library code, same seed).
    for name in ("fx", "cx"):
        assert r["summary"]["all_images"][name]["value"] == pytest.approx(cli["all_images"][name]["value"], rel=1e-9)
        assert r["summary"]["all_images_default_model"][name]["value"] == pytest.approx(
            cli["all_images_default_model"][name]["value"], rel=1e-9)
    assert r["all_images"].camera_matrix[0, 0] == pytest.approx(cli["all_images"]["fx"]["value"], rel=1e-9)


@pytest.mark.skipif(not os.path.isdir(STEREO), reason="real captures absent (../shared/data)")
def test_real_handeye_matches_the_cli_and_the_tour(tmp_path):
    require_real_data()
    cli = cli_json("calibrate", "handeye", "--poses", HANDEYE_POSES, "-o", tmp_path / "h.yaml", "--json")
    he = flexvi.calibrate_handeye(poses=HANDEYE_POSES)
    np.testing.assert_allclose(he.T_flange_camera, np.array(cli["T_flange_camera"]), rtol=1e-12, atol=1e-9)
    # docs/tour.md: Var_sum 0.749 mm^2 over the 17 poses.
    assert he.translation_variance_sum == pytest.approx(0.749, abs=0.002)
    poses = flexvi.read_poses(HANDEYE_POSES)
    he2 = flexvi.calibrate_handeye(poses["T_base_flange"], poses["T_camera_target"], unit=poses["unit"])
    np.testing.assert_allclose(he2.X, he.X, atol=1e-9)


@pytest.mark.skipif(not os.path.isdir(STEREO), reason="real captures absent (../shared/data)")
def test_real_stereo_matches_the_cli(tmp_path):
    require_real_data()
    left, right = os.path.join(STEREO, "cam1_0[0-4]*.jpg"), os.path.join(STEREO, "cam2_0[0-4]*.jpg")
    cli = cli_json("calibrate", "stereo", "--left", left, "--right", right, "--pattern", PATTERN, "-o",
                   tmp_path / "s.yaml", "--json", "--std-dev-method", "covariance")
    s = flexvi.calibrate_stereo(left, right, PATTERN, std_dev_method="covariance")
    np.testing.assert_allclose(s.M1, np.array(cli["M1"]), rtol=1e-10)
    np.testing.assert_allclose(s.T, cli["T"], rtol=1e-10)
    assert s.rms == pytest.approx(cli["rms"], rel=1e-10)
    assert s.pairs_used == cli["pairs_used"]
    assert abs(s.baseline - 53.1) < 1.0  # docs/tour.md
    mine = json.loads(s.to_json())
    for key in ("M1", "D1", "M2", "D2", "R", "T", "F", "pairs", "coverage", "std_dev", "pairs_used"):
        assert mine[key] == cli[key], key


def test_real_stereo_repeatability_gives_the_cli_summary(tmp_path):
    require_real_data()
    left, right = os.path.join(STEREO, "cam1_0[0-3]*.jpg"), os.path.join(STEREO, "cam2_0[0-3]*.jpg")
    run_cli("experiment", "stereo-repeatability", "--left", left, "--right", right, "--pattern", PATTERN,
            "--runs", 2, "--subsets", 3, "--subset-size", 5, "--out", tmp_path / "sr")
    cli = json.load(open(tmp_path / "sr" / "summary.json"))
    r = flexvi.stereo_repeatability(left, right, PATTERN, runs=2, subsets=3, subset_size=5)
    assert r["summary"]["pairs_available"] == cli["pairs_available"] == r["pairs_available"]
    np.testing.assert_allclose(r["summary"]["T_variance"]["plain"], cli["T_variance"]["plain"], rtol=1e-6)
    np.testing.assert_allclose(r["T_variance"]["repeatable"], cli["T_variance"]["repeatable"], rtol=1e-6)
    assert r["repeatable"]["F"].shape == (2, 3, 3)
    # The runs' baselines: the rig is 53.1 mm wide (docs/tour.md).
    assert np.all(np.abs(np.linalg.norm(r["plain"]["T"], axis=1) - 53.1) < 2.0)
