"""flexvi.detect and flexvi.calibrate_camera: the command line's numbers on the same
images, the synthetic truth, point arrays, files, errors, progress and Ctrl-C."""
import json
import os
import signal
import threading

import numpy as np
import pytest

import flexvi
from conftest import PATTERN, STEREO, cli_json, require_real_data, run_cli

NAMES = ["fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"]


def test_error_is_a_value_error_with_the_cli_text(tmp_path):
    assert issubclass(flexvi.Error, ValueError)
    with pytest.raises(flexvi.Error) as e:
        flexvi.Pattern("chessboard:9x7")
    code, _, err = run_cli("calibrate", "camera", "--images", tmp_path, "--pattern", "chessboard:9x7", "-o",
                           tmp_path / "c.yaml", check=False)
    assert code == 2
    assert err.strip().splitlines()[-1] == "flexvi: error: " + str(e.value)


def test_missing_images_raise_flexvi_error(tmp_path):
    with pytest.raises(flexvi.Error, match="no"):
        flexvi.detect(str(tmp_path / "nothing_*.png"), PATTERN, no_cache=True)
    with pytest.raises(flexvi.Error, match="pattern"):
        flexvi.calibrate_camera(str(tmp_path / "*.png"))


def test_detect_finds_the_rendered_corners(synth_set):
    folder, truth = synth_set
    dets = flexvi.detect(str(folder / "*.png"), PATTERN, no_cache=True)
    assert len(dets) == 14 and all(d.found for d in dets)
    errors = []
    for d, v in zip(dets, truth["views"]):
        assert os.path.basename(d.file) == v["file"]
        assert d.points.shape == (63, 2)
        errors.append(np.linalg.norm(d.points - np.array(v["points"]), axis=1))
    errors = np.concatenate(errors)
    # Rendered with blur 0.7 px and noise 2 grey levels: the detector lands within a few
    # hundredths of a pixel (docs/benchmarks.md), never a corner off by a pixel.
    assert np.sqrt(np.mean(errors ** 2)) < 0.1 and errors.max() < 0.5


def test_detect_detects_as_the_command_line_with_every_detection_option(synth_set, tmp_path):
    # Python's detector options are the command line's (ops::DetectionRequest): with
    # opencv_corners the full-resolution search too (which Python once left out: corners
    # 0.004 px apart), and min_corners.
    folder, _ = synth_set
    images = folder / "img_00[0-5].png"
    for options, flags in (({"opencv_corners": True}, ["--opencv-corners"]),
                           ({"opencv_corners": True, "detector": "sector", "min_corners": 12},
                            ["--opencv-corners", "--detector", "sector", "--min-corners", "12"]),
                           ({}, [])):
        cli = cli_json("detect", "--images", images, "--pattern", PATTERN, "--no-cache", *flags)
        dets = flexvi.detect(str(images), PATTERN, no_cache=True, **options)
        flexvi.write_detections(tmp_path / "py.json", PATTERN, dets)
        assert json.load(open(tmp_path / "py.json")) == cli, options
    with pytest.raises(flexvi.Error, match="'min_corners' must be between 4 and 100000"):
        flexvi.detect(str(images), PATTERN, no_cache=True, min_corners=3)
    with pytest.raises(flexvi.Error, match="'detector' must be one of classic, sector"):
        flexvi.detect(str(images), PATTERN, no_cache=True, detector="fast")


def test_detect_from_a_list_of_paths_and_the_detections_file(synth_set, tmp_path):
    folder, _ = synth_set
    files = sorted(str(p) for p in folder.glob("*.png"))[:3]
    dets = flexvi.detect(files, flexvi.Pattern(PATTERN), no_cache=True)
    flexvi.write_detections(tmp_path / "d.json", PATTERN, dets)
    pattern, back = flexvi.read_detections(tmp_path / "d.json")
    assert str(pattern) == "chessboard:9x7:20mm" and pattern.spacing == 20
    assert len(back) == 3 and np.allclose(back[1].points, dets[1].points, atol=1e-9)
    # The command line reads what Python wrote and writes what Python reads.
    run_cli("detect", "--images", folder / "img_00[0-2].png", "--pattern", PATTERN, "--no-cache", "-o", tmp_path / "c.json")
    _, cli = flexvi.read_detections(tmp_path / "c.json")
    assert np.allclose(cli[2].points, dets[2].points, atol=1e-6)


def test_calibrate_camera_gives_the_cli_numbers(synth_set, tmp_path):
    folder, _ = synth_set
    cli = cli_json("calibrate", "camera", "--images", folder / "*.png", "--pattern", PATTERN, "-o", tmp_path / "c.yaml",
                   "--no-cache", "--json")
    cal = flexvi.calibrate_camera(str(folder / "*.png"), PATTERN, no_cache=True)
    assert cal.camera_matrix.shape == (3, 3) and cal.dist_coeffs.shape == (5,)
    np.testing.assert_allclose(cal.camera_matrix, np.array(cli["camera_matrix"]), rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(cal.dist_coeffs, cli["distortion_coefficients"], rtol=1e-9, atol=1e-12)
    assert cal.rms == pytest.approx(cli["rms"], rel=1e-12)
    assert cal.std_dev_method == cli["std_dev_method"]
    for name in NAMES:
        assert cal.std_dev[name] == pytest.approx(cli["std_dev"][name], rel=1e-9)
        assert cal.std_dev_covariance[name] == pytest.approx(cli["std_dev_covariance"][name], rel=1e-9)
    assert [os.path.basename(v["file"]) for v in cal.views] == [os.path.basename(v["file"]) for v in cli["views_used"]]
    assert cal.points_used == cli["points_used"] and cal.converged == cli["converged"]
    assert np.allclose(cal.board_warp, cli["board_warp"]["value"])
    # The YAML file is the command line's, line for line but for the time it was written.
    def lines(text):
        return [l for l in text.splitlines() if not l.startswith("calibration_time")]
    assert lines(cal.to_yaml()) == lines(open(tmp_path / "c.yaml").read())
    # to_json is the command line's --json, every key (test_parity.py: number for number).
    mine = json.loads(cal.to_json())
    assert set(mine) == set(cli) and mine["report_kind"] == "camera"
    for key in ("camera_matrix", "distortion_coefficients", "std_dev", "points_used", "coverage", "mixed_cameras",
                "board_warp"):
        assert mine[key] == cli[key], key


def test_calibrate_camera_against_the_truth(synth_set):
    folder, truth = synth_set
    cal = flexvi.calibrate_camera(str(folder / "*.png"), PATTERN, no_cache=True, bootstrap_samples=40)
    t = truth["intrinsics"]
    for name in ("fx", "fy", "cx", "cy"):
        err = cal.camera.params[name] - t[name]
        # Within 5 of the std devs the bootstrap reports, and within 5 px.
        assert abs(err) < 5 * cal.std_dev[name] + 0.5 and abs(err) < 5, (name, err, cal.std_dev[name])
    assert cal.rms < 0.2 and len(cal.views) == 14
    assert cal.image_size == (truth["image_width"], truth["image_height"])


def test_calibrate_camera_from_point_arrays_against_the_truth():
    cam = flexvi.example_camera()
    obj, img = flexvi.project_views(cam, PATTERN, count=20, noise_px=0.1, seed=4)
    assert obj[0].shape == (63, 3) and img[0].shape == (63, 2)
    cal = flexvi.calibrate_camera(object_points=obj, image_points=img, image_size=(cam.width, cam.height),
                                  std_dev_method="covariance", no_board_warp=True, outlier_sigmas=0)
    truth = cam.params
    for name in ("fx", "fy", "cx", "cy", "k1", "k2"):
        err = cal.camera.params[name] - truth[name]
        assert abs(err) < 4 * cal.std_dev[name], (name, err, cal.std_dev[name])
    # 0.1 px per coordinate, over 2 coordinates: an RMS of about 0.14 px, less the fit's dof.
    assert 0.12 < cal.rms < 0.15
    # The same arrays as one (V, N, D) array.
    cal2 = flexvi.calibrate_camera(object_points=np.stack(obj), image_points=np.stack(img),
                                   image_size=(cam.width, cam.height), std_dev_method="covariance",
                                   no_board_warp=True, outlier_sigmas=0)
    np.testing.assert_allclose(cal2.camera_matrix, cal.camera_matrix, rtol=1e-12)
    with pytest.raises(flexvi.Error, match="image_size"):
        flexvi.calibrate_camera(object_points=obj, image_points=img)
    with pytest.raises(flexvi.Error, match=r"\(N, 2\)"):
        flexvi.calibrate_camera(object_points=obj, image_points=[p[:, :1] for p in img], image_size=(1360, 1024))


def test_fixed_parameters_are_named_not_zero():
    cam = flexvi.example_camera()
    obj, img = flexvi.project_views(cam, PATTERN, count=12, noise_px=0.1, seed=2)
    cal = flexvi.calibrate_camera(object_points=obj, image_points=img, image_size=(1360, 1024), fix_k3=True,
                                  std_dev_method="covariance")
    assert cal.std_dev["k3"] == "fixed" and cal.dist_coeffs[4] == 0
    assert isinstance(cal.std_dev["fx"], float)


def test_camera_files_round_trip(synth_set, tmp_path):
    folder, truth = synth_set
    run_cli("calibrate", "camera", "--images", folder / "*.png", "--pattern", PATTERN, "-o", tmp_path / "cli.yaml",
            "--no-cache", "--std-dev-method", "covariance")
    cam = flexvi.read_camera(tmp_path / "cli.yaml")
    assert cam.width == 1360 and abs(cam.params["fx"] - truth["intrinsics"]["fx"]) < 5
    flexvi.write_camera(tmp_path / "py.yaml", cam)
    back = flexvi.read_camera(tmp_path / "py.yaml")
    np.testing.assert_allclose(back.camera_matrix, cam.camera_matrix, rtol=1e-12)
    np.testing.assert_allclose(back.dist_coeffs, cam.dist_coeffs, rtol=1e-9, atol=1e-15)
    flexvi.write_ros_camera_info(tmp_path / "ros.yaml", cam)
    assert "distortion_model: plumb_bob" in open(tmp_path / "ros.yaml").read()
    # Files are not replaced by a failed write, and an existing folder is refused.
    with pytest.raises(flexvi.Error):
        flexvi.write_camera(tmp_path, cam)


def test_camera_project_unproject_are_inverse():
    cam = flexvi.Camera(np.array([[1000.0, 0, 320], [0, 1001, 240], [0, 0, 1]]), [-0.2, 0.1, 0.001, -0.002, 0.0],
                        640, 480)
    p = np.array([[0.1, -0.05, 1.0], [-0.2, 0.1, 2.0], [0.0, 0.0, 1.0]])
    px = cam.project(p)
    np.testing.assert_allclose(px[2], [320, 240], atol=1e-12)
    np.testing.assert_allclose(cam.unproject(px), p[:, :2] / p[:, 2:], atol=1e-9)
    with pytest.raises(flexvi.Error):
        flexvi.Camera(np.eye(3), [0.1, 0.2], 640, 480)


def test_undistort_maps_send_ideal_pixels_to_distorted_ones(synth_set):
    folder, truth = synth_set
    cam = flexvi.read_camera(folder / "true_camera.yaml")
    maps = flexvi.undistort_maps(cam, alpha=0.0)
    assert maps["map_x"].shape == (1024, 1360) and maps["map_x"].dtype == np.float32
    k2 = maps["new_camera_matrix"]
    # A point's distorted pixel (Camera.project) and its ideal pixel under K': the map at the
    # ideal pixel points at the distorted one.
    pts = np.array([[100.0, -80, 600], [-150, 120, 700], [20, 30, 500]])
    distorted = cam.project(pts)
    ideal = (k2 @ (pts / pts[:, 2:]).T).T[:, :2]
    for (u, v), (x, y) in zip(ideal, distorted):
        iu, iv = int(round(u)), int(round(v))
        # Bilinear neighbourhood: the map moves by about a pixel a pixel.
        assert abs(maps["map_x"][iv, iu] - (x + (iu - u))) < 0.1
        assert abs(maps["map_y"][iv, iu] - (y + (iv - v))) < 0.1
    image = np.zeros((1024, 1360), np.uint8)
    image[500:524, 600:624] = 255
    out = flexvi.undistort(cam, image)
    assert out.shape == image.shape and out.dtype == np.uint8 and out.max() == 255
    with pytest.raises(flexvi.Error, match="1360x1024"):
        flexvi.undistort(cam, np.zeros((10, 10), np.uint8))


def test_progress_is_called_and_its_errors_propagate(synth_set):
    folder, _ = synth_set
    calls = []
    flexvi.calibrate_camera(str(folder / "*.png"), PATTERN, no_cache=True, bootstrap_samples=20,
                            progress=lambda stage, done, total: calls.append((stage, done, total)))
    stages = {c[0] for c in calls}
    assert {"detecting", "bootstrap"} <= stages
    assert ("detecting", 14, 14) in calls and max(c[1] for c in calls if c[0] == "bootstrap") <= 20

    def fail(stage, done, total):
        raise ZeroDivisionError("from the callback")

    with pytest.raises(ZeroDivisionError, match="from the callback"):
        flexvi.detect(str(folder / "*.png"), PATTERN, no_cache=True, progress=fail)


def test_ctrl_c_stops_a_long_call_and_the_gil_is_released(synth_set):
    folder, _ = synth_set
    seen = []
    ticks = []
    stop = threading.Event()

    def counter():  # runs only while the long call has released the GIL
        while not stop.is_set():
            ticks.append(1)
            stop.wait(0.01)

    def progress(stage, done, total):
        seen.append((stage, done, total))
        if stage == "subset calibrations" and done == 20:
            os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C, 20 calibrations in

    t = threading.Thread(target=counter)
    t.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            # 5000 calibrations of 8 images: minutes of work, stopped after 20.
            flexvi.true_intrinsics(str(folder / "*.png"), PATTERN, runs=5000, size=8, no_cache=True,
                                   progress=progress)
    finally:
        stop.set()
        t.join()
    runs = [d for s, d, n in seen if s == "subset calibrations"]
    # The work stops at its next progress reports: a few more runs finish, not thousands.
    assert 20 <= max(runs) < 200, max(runs)
    assert len(ticks) > 3
    # The module works on after an interrupt.
    assert len(flexvi.detect(str(folder / "img_000.png"), PATTERN, no_cache=True)) == 1


@pytest.mark.skipif(not os.path.isdir(STEREO), reason="real captures absent (../shared/data)")
def test_real_camera_opencv_compatible_matches_the_cli(tmp_path):
    require_real_data()
    images = os.path.join(STEREO, "cam1_0[0-3]*.jpg")
    cli = cli_json("calibrate", "camera", "--images", images, "--pattern", PATTERN, "-o", tmp_path / "c.yaml",
                   "--opencv-compatible", "--std-dev-method", "covariance", "--json")
    cal = flexvi.calibrate_camera(images, PATTERN, opencv_compatible=True, std_dev_method="covariance")
    np.testing.assert_allclose(cal.camera_matrix, np.array(cli["camera_matrix"]), rtol=1e-12, atol=1e-9)
    assert cal.rms == pytest.approx(cli["rms"], rel=1e-12)
    assert len(cal.views) == len(cli["views_used"])
    # docs/tour.md: fx about 2597 on all 119 views; on these 40, within 15 px.
    assert abs(cal.camera.params["fx"] - 2597) < 15
