"""One implementation per operation (issue 22): the command line's --json and Python's
to_json() are the same text, key for key and number for number, and a refused input is
refused by both with the same message (src/flexvi/ops/)."""
import json
import os

import numpy as np
import pytest

import flexvi
from conftest import PATTERN, run_cli
from test_stereo_handeye import R_TRUE, T_TRUE, rotation, stereo_arrays


def cli_error(*args):
    code, out, err = run_cli(*args, check=False)
    assert code == 2 and out == "", (code, out, err)
    line = err.strip().splitlines()[-1]
    assert line.startswith("flexvi: error: "), err
    return line[len("flexvi: error: "):]


@pytest.fixture(scope="module")
def stereo_set(tmp_path_factory):
    """A rig of two example cameras (test_stereo_handeye's truth), calibrated from arrays
    and written as stereo YAML, and 6 rendered image pairs of the 9x7 board."""
    folder = tmp_path_factory.mktemp("stereo_set")
    cam, O, L, R, _ = stereo_arrays()
    s = flexvi.calibrate_stereo(object_points=O, left_points=L, right_points=R, image_size=(1360, 1024),
                                pattern=PATTERN, std_dev_method="covariance", no_metric_scale=True)
    flexvi.write_stereo(folder / "stereo.yaml", s)
    T_rl = np.eye(4)
    T_rl[:3, :3], T_rl[:3, 3] = R_TRUE, T_TRUE
    rng = np.random.default_rng(11)
    centre = flexvi.Pattern(PATTERN).points().mean(axis=0)
    for i in range(6):
        T = np.eye(4)
        T[:3, :3] = rotation(rng.uniform(-0.3, 0.3, 3))
        T[:3, 3] = np.array([rng.uniform(50, 70), rng.uniform(-20, 20), rng.uniform(650, 750)]) - T[:3, :3] @ centre
        flexvi.render_target(T, seed=2 * i + 1, path=folder / f"left_{i:03d}.png")
        flexvi.render_target(T_rl @ T, seed=2 * i + 2, path=folder / f"right_{i:03d}.png")
    return folder


def test_check_stereo_python_equals_the_command_line(stereo_set, tmp_path):
    d = stereo_set
    text = run_cli("check", "stereo", "--stereo", d / "stereo.yaml", "--left", d / "left_*.png", "--right",
                   d / "right_*.png", "--pattern", PATTERN, "--cache", tmp_path / "c", "--json")[1]
    cli = json.loads(text)
    py = flexvi.check_stereo(str(d / "stereo.yaml"), str(d / "left_*.png"), str(d / "right_*.png"), PATTERN,
                             cache=tmp_path / "c")
    assert json.loads(py.to_json()) == cli and py.to_json() + "\n" == text
    assert cli["pairs_checked"] == 6 and "cameras_disagree_along_baseline" in cli["pairs"][0]
    # Rendered at the truth, checked with the calibration: 20 mm within a few microns.
    assert abs(cli["mean_error"]) < 0.01 and cli["nominal"] == 20 and cli["unit"] == "mm"
    assert py.mean_error == cli["mean_error"] and py["mean_abs_error"] == cli["mean_abs_error"]
    assert len(py.errors) == cli["distances"]
    # A rig in memory (no unit) and the same options by keyword: the same object.
    rig, unit = flexvi.read_stereo(d / "stereo.yaml")
    assert unit == "mm"
    py2 = flexvi.check_stereo(rig, pattern=PATTERN, left=d / "left_*.png", right=d / "right_*.png",
                              max_pair_rms=1.0, detector="classic", no_cache=True)
    assert json.loads(py2.to_json()) == cli


def test_check_stereo_refusals_are_the_same_in_both(stereo_set):
    d = stereo_set
    common = ["--stereo", d / "stereo.yaml", "--left", d / "left_*.png", "--right", d / "right_*.png", "--no-cache"]
    cases = [
        # The rig in mm, the pattern in metres: every distance 1000 times off.
        (["--pattern", "chessboard:9x7:0.02m"], dict(pattern="chessboard:9x7:0.02m"), "the stereo file is in mm"),
        # No pair passes a zero RMS: nothing checked is an error, not a result of zeros.
        (["--pattern", PATTERN, "--max-pair-rms", "0"], dict(pattern=PATTERN, max_pair_rms=0.0),
         "no pair is consistent with the rig"),
    ]
    for cli_args, kwargs, text in cases:
        message = cli_error("check", "stereo", *common, *cli_args)
        assert text in message, message
        with pytest.raises(flexvi.Error) as e:
            flexvi.check_stereo(d / "stereo.yaml", d / "left_*.png", d / "right_*.png", no_cache=True, **kwargs)
        assert str(e.value) == message


def test_check_stereo_options_are_the_tables(stereo_set):
    d = stereo_set
    with pytest.raises(TypeError, match="unknown keyword argument 'max_pair_rmss'"):
        flexvi.check_stereo(d / "stereo.yaml", max_pair_rmss=1)
    with pytest.raises(flexvi.Error, match="'max_pair_rms' must be at least 0 px"):
        flexvi.check_stereo(d / "stereo.yaml", pattern=PATTERN, max_pair_rms=-1.0)
    with pytest.raises(flexvi.Error, match="'detector' must be one of classic, sector"):
        flexvi.check_stereo(d / "stereo.yaml", pattern=PATTERN, detector="fast")


def test_locate_python_equals_the_command_line(synth_set, tmp_path):
    folder, truth = synth_set
    image, camera = folder / "img_000.png", folder / "true_camera.yaml"
    text = run_cli("locate", "--camera", camera, "--images", image, "--pattern", PATTERN, "--no-cache", "--json",
                   "-o", tmp_path / "l.json")[1]
    assert open(tmp_path / "l.json").read() == text  # -o writes the same object
    py = flexvi.locate(camera, image, PATTERN, no_cache=True)
    assert py.to_json() + "\n" == text
    cli = json.loads(text)
    # The same keys in both (Python's dict lacked translation and quaternion_xyzw).
    assert set(cli) == {"T_camera_target", "translation", "quaternion_xyzw", "unit", "rms_px",
                        "homography_target_to_undistorted_px", "image"}
    # The rendered pose: within 0.05 mm and 1e-4 of a rotation at 760 mm.
    T = np.array(truth["views"][0]["T_camera_target"])
    assert np.abs(py.T_camera_target[:3, 3] - T[:3, 3]).max() < 0.05
    assert np.abs(py.T_camera_target[:3, :3] - T[:3, :3]).max() < 1e-4
    assert py.rms_px < 0.05 and py.unit == "mm"
    # A camera in memory and a list of one image: the same numbers.
    again = json.loads(flexvi.locate(flexvi.read_camera(camera), [image], flexvi.Pattern(PATTERN),
                                     detector="classic", min_corners=8).to_json())
    assert again == cli


def test_locate_refusals_are_the_same_in_both(synth_set):
    folder, _ = synth_set
    camera = folder / "true_camera.yaml"
    message = cli_error("locate", "--camera", camera, "--images", folder / "img_00[01].png", "--pattern", PATTERN,
                        "--no-cache")
    assert message == "give one image (the glob matches 2)"
    with pytest.raises(flexvi.Error) as e:
        flexvi.locate(camera, str(folder / "img_00[01].png"), PATTERN, no_cache=True)
    assert str(e.value) == message
    # Another pattern than the rendered one: not found, the same line in both.
    message = cli_error("locate", "--camera", camera, "--images", folder / "img_000.png", "--pattern",
                        "chessboard:7x5:20", "--no-cache")
    with pytest.raises(flexvi.Error) as e:
        flexvi.locate(camera, folder / "img_000.png", "chessboard:7x5:20", no_cache=True)
    assert str(e.value) == message


def test_triangulate_python_equals_the_command_line(stereo_set, tmp_path):
    d = stereo_set
    cam, _, L, R, truth = stereo_arrays(noise=0.0, n=1, seed=5)
    flexvi.write_point_pairs(tmp_path / "p.csv", L[0], R[0])
    text = run_cli("triangulate", "--stereo", d / "stereo.yaml", "--points", tmp_path / "p.csv")[1]
    # The pixels as the file holds them (written to 6 significant digits).
    points, epi = flexvi.triangulate(d / "stereo.yaml", *flexvi.read_point_pairs(tmp_path / "p.csv"))
    # The CSV's rows are Python's numbers as printed (%.6f, epipolar %.4f).
    rows = ["%.6f,%.6f,%.6f,%.4f" % (*p, e) for p, e in zip(points, epi)]
    assert text == "x_mm,y_mm,z_mm,epipolar_px\n" + "".join(r + "\n" for r in rows)
    # With the calibrated rig, neighbours along the board's rows 20 mm apart (within 0.02 mm),
    # and the true points within 1 mm at 650 mm (the calibration's own offset is about 0.5).
    rows_of_9 = points.reshape(7, 9, 3)
    assert np.abs(np.linalg.norm(np.diff(rows_of_9, axis=1), axis=2) - 20).max() < 0.02
    assert np.abs(points - truth[0]).max() < 1


def test_rectify_maps_and_images_equal_the_command_lines(stereo_set, tmp_path):
    cv2 = pytest.importorskip("cv2")
    d = stereo_set
    run_cli("rectify", "--stereo", d / "stereo.yaml", "--left", d / "left_00[01].png", "--right",
            d / "right_00[01].png", "--lines", 0, "--alpha", 0.5, "--maps", "--out-dir", tmp_path / "r")
    py = flexvi.rectify(d / "stereo.yaml", alpha=0.5)
    fs = cv2.FileStorage(str(tmp_path / "r" / "rectify_maps.yml.gz"), cv2.FILE_STORAGE_READ)
    for name in ("left_map_x", "left_map_y", "right_map_x", "right_map_y"):
        assert np.array_equal(fs.getNode(name).mat(), py[name]), name
    # Each pair through Python's maps and cv2.remap: the command line's pixels, every one.
    for i in range(2):
        left = cv2.imread(str(d / f"left_{i:03d}.png"), cv2.IMREAD_COLOR)
        right = cv2.imread(str(d / f"right_{i:03d}.png"), cv2.IMREAD_COLOR)
        lr = cv2.remap(left, py["left_map_x"], py["left_map_y"], cv2.INTER_LINEAR)
        rr = cv2.remap(right, py["right_map_x"], py["right_map_y"], cv2.INTER_LINEAR)
        cli = cv2.imread(str(tmp_path / "r" / f"left_{i:03d}_rectified.png"), cv2.IMREAD_COLOR)
        assert np.array_equal(cli, np.hstack([lr, rr]))
    # The same bound refused by both.
    message = cli_error("rectify", "--stereo", d / "stereo.yaml", "--out-dir", tmp_path / "r2", "--lines", "501")
    assert "--lines" in message
    with pytest.raises(flexvi.Error, match="'alpha' must be between 0 and 1"):
        flexvi.rectify(d / "stereo.yaml", alpha=1.5)


def test_undistort_equals_the_command_line_pixel_for_pixel(synth_set, tmp_path):
    cv2 = pytest.importorskip("cv2")
    folder, _ = synth_set
    camera = folder / "true_camera.yaml"
    run_cli("undistort", "--camera", camera, "--images", folder / "img_000.png", "--alpha", 0.3, "--out-dir",
            tmp_path / "u")
    cli = cv2.imread(str(tmp_path / "u" / "img_000.png"), cv2.IMREAD_UNCHANGED)
    image = cv2.imread(str(folder / "img_000.png"), cv2.IMREAD_UNCHANGED)
    py = flexvi.undistort(camera, image, alpha=0.3)
    assert py.shape == cli.shape and np.array_equal(py, cli)
    maps = flexvi.undistort_maps(camera, alpha=0.3)
    assert np.array_equal(cv2.remap(image, maps["map_x"], maps["map_y"], cv2.INTER_LINEAR), cli)
    # And not by accident: another alpha gives other pixels.
    assert not np.array_equal(flexvi.undistort(camera, image, alpha=1.0), cli)
