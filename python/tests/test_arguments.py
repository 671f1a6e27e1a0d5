"""Python keeps the command line's promises (issue 24 part 5, issue 23 part 3): the same
bounds before any work, no NaN or infinity in or out, each image once, wrong types and
keywords as one-line TypeErrors naming the argument, results' warnings through
warnings.warn (flexvi.Warning)."""
import inspect
import math
import os
import warnings

import numpy as np
import pytest

import flexvi
from flexvi import _arguments
from conftest import PATTERN, run_cli

FUNCTIONS = sorted(k for k, v in vars(flexvi).items()
                   if callable(v) and not isinstance(v, type) and not k.startswith("_")
                   and getattr(v, "__module__", "") != "flexvi.service_client" and hasattr(v, "__signature__"))


def params_of(name):
    f = getattr(flexvi, name)
    return _arguments.parse_signature(f.__doc__, name)


def one_line(e):
    text = str(e.value)
    assert "\n" not in text and "Unable to cast" not in text and "incompatible" not in text, text
    return text


def test_every_function_is_checked():
    # The module's functions, each wrapped (a new one is too, with no code of its own).
    assert len(FUNCTIONS) >= 30 and "calibrate_camera" in FUNCTIONS and "synth_handeye" in FUNCTIONS
    native = [k for k, v in vars(flexvi._flexvi).items() if callable(v) and not isinstance(v, type)
              and not k.startswith("_")]
    assert set(native) <= set(FUNCTIONS)
    sig = inspect.signature(flexvi.synth_camera)
    assert str(sig.parameters["views"]) == "views=24" and sig.parameters["views"].kind == inspect.Parameter.KEYWORD_ONLY


# --- Bounds: the command line's limits, with its numbers, before any work -------------------

BOUNDS = [
    # (call, the message's text, the command line refusing the same)
    (lambda d: flexvi.synth_camera(d / "s", views=10 ** 6), r"views must be in 1\.\.10000",
     ["synth", "camera", "--out", "{d}/c", "--views", "1000000"]),
    (lambda d: flexvi.synth_camera(d / "s", views=0), r"views must be in 1\.\.10000", None),
    (lambda d: flexvi.synth_camera(d / "s", blur=25), r"blur must be in 0\.\.20",
     ["synth", "camera", "--out", "{d}/c", "--blur", "25"]),
    (lambda d: flexvi.synth_camera(d / "s", noise=101), r"noise must be in 0\.\.100",
     ["synth", "camera", "--out", "{d}/c", "--noise", "101"]),
    (lambda d: flexvi.render_target(np.eye(4), blur=-1), r"blur must be in 0\.\.20", None),
    (lambda d: flexvi.project_views(flexvi.example_camera(), PATTERN, count=10 ** 7), r"count must be in 1\.\.10000",
     None),
    (lambda d: flexvi.project_views(flexvi.example_camera(), "chessboard:1000x1000:1", count=100),
     "10,000,000 correspondences", None),
    (lambda d: flexvi.synth_handeye(poses=10 ** 6), r"poses must be in 3\.\.100000",
     ["synth", "handeye", "-o", "{d}/p.json", "--poses", "1000000"]),
    (lambda d: flexvi.synth_handeye(poses=5, outliers=5), r"outliers must be in 0\.\.4", None),
    (lambda d: flexvi.handeye_outliers(poses="unused.json", thresholds=[0.1 * k for k in range(10 ** 6)]),
     "limit is 1000", ["experiment", "handeye-outliers", "--poses", "unused.json", "--out", "{d}/o",
                       "--thresholds", "0:100000:0.1"]),
    (lambda d: flexvi.stereo_repeatability(runs=10 ** 6), r"runs must be in 2\.\.100000",
     ["experiment", "stereo-repeatability", "--left", "x", "--right", "y", "--pattern", PATTERN, "--out", "{d}/r",
      "--runs", "1000000"]),
    (lambda d: flexvi.stereo_repeatability(subsets=0), r"subsets must be in 1\.\.100000", None),
    (lambda d: flexvi.stereo_repeatability(subset_size=10 ** 6), r"subset_size must be in 3\.\.100000", None),
    (lambda d: flexvi.calibrate_stereo(repeatable=True, subsets=10 ** 6), r"'subsets' must be between 1 and 100000", None),
    (lambda d: flexvi.true_intrinsics("unused/*.png", PATTERN, runs=10 ** 7), r"2\.\.1000000",
     ["experiment", "true-intrinsics", "--images", "unused/*.png", "--pattern", PATTERN, "--out", "{d}/t",
      "--runs", "10000000"]),
    (lambda d: flexvi.calibrate_camera("unused/*.png", PATTERN, bootstrap_samples=10 ** 6),
     r"'bootstrap_samples' must be between 10 and 100000",
     ["calibrate", "camera", "--images", "unused/*.png", "--pattern", PATTERN, "-o", "{d}/c.yaml",
      "--bootstrap-samples", "1000000"]),
    (lambda d: flexvi.calibrate_handeye(poses="unused.json", bootstrap=10 ** 6), r"0\.\.100000", None),
    (lambda d: flexvi.undistort_maps(flexvi.example_camera(), alpha=2), "'alpha' must be between 0 and 1", None),
    (lambda d: flexvi.undistort_maps(flexvi.Camera(np.array([[1e3, 0, 5e4], [0, 1e3, 5e4], [0, 0, 1]]),
                                                   [0, 0, 0, 0], 100000, 100000)), "150 megapixels", None),
    (lambda d: flexvi.Camera(np.eye(3), [0, 0, 0, 0], 200000, 10), r"1\.\.100000", None),
]


@pytest.mark.parametrize("case", range(len(BOUNDS)))
def test_bounds_refused_before_any_work(case, tmp_path):
    call, message, cli = BOUNDS[case]
    with pytest.raises(flexvi.Error, match=message):
        call(tmp_path)
    assert os.listdir(tmp_path) == []  # nothing written, nothing staged
    if cli:  # the command line refuses the same value
        code, _, err = run_cli(*[a.replace("{d}", str(tmp_path)) for a in cli], check=False)
        assert code == 2 and err.startswith("flexvi: error:"), err


# --- NaN and infinity: refused in, never out -------------------------------------------------

def float_params():
    for name in FUNCTIONS:
        for p in params_of(name) or []:
            if p.type.lower() in ("float", "list[float]"):
                yield name, p.name, p.type


@pytest.mark.parametrize("name,param,ptype", list(float_params()))
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_every_float_argument_refuses_nan_and_infinity(name, param, ptype, bad):
    value = [1.0, bad] if ptype.lower() == "list[float]" else bad
    with pytest.raises(flexvi.Error, match="finite") as e:
        getattr(flexvi, name)(**{param: value})
    assert str(e.value).startswith(name + "(): argument '" + param)


def test_float_arguments_found():
    found = {(n, p) for n, p, _ in float_params()}
    assert {("synth_handeye", "translation_noise"), ("synth_handeye", "rotation_noise"),
            ("handeye_outliers", "thresholds"), ("calibrate_camera", "outlier_sigmas"), ("rectify", "alpha"),
            ("check_stereo", "max_pair_rms")} <= found


def test_synth_handeye_and_thresholds_nan_and_inf():
    with pytest.raises(flexvi.Error, match="translation_noise.*finite"):
        flexvi.synth_handeye(translation_noise=math.inf)
    with pytest.raises(flexvi.Error, match="thresholds.*finite"):
        flexvi.handeye_outliers(poses="unused.json", thresholds=[math.nan])
    with pytest.raises(flexvi.Error, match="finite"):
        flexvi.render_target(np.diag([1.0, 1.0, 1.0, math.nan]))
    # The command line refuses them too.
    code, _, err = run_cli("synth", "handeye", "-o", "/nonexistent/p.json", "--translation-noise", "inf", check=False)
    assert code == 2 and "finite" in err


def test_triangulate_never_returns_nan_or_infinity():
    cam = flexvi.example_camera()
    with pytest.raises(flexvi.Error, match="baseline"):
        flexvi.StereoRig(cam, cam, np.eye(3), [0, 0, 0])  # T = 0: every point NaN before
    with pytest.raises(flexvi.Error, match="baseline"):
        flexvi.StereoRig(cam, cam, np.eye(3), [1e10, 0, 0])
    rig = flexvi.StereoRig(cam, cam, np.eye(3), [-120, 0, 0])
    # The same pixel in both cameras of a rectified rig: parallel rays, a point at infinity.
    with pytest.raises(flexvi.Error, match="no finite depth"):
        flexvi.triangulate(rig, [[684.0, 506.0]], [[684.0, 506.0]])
    # Off the centre, zero disparity gave z = 3.4e21 (rounding of a point at infinity), and
    # negative disparity a point behind the cameras: neither is a point.
    for left, right in (([700.0, 500.0], [700.0, 500.0]), ([650.0, 500.0], [700.0, 500.0])):
        with pytest.raises(flexvi.Error, match="point pair 2 .* has no finite depth in front of both cameras"):
            flexvi.triangulate(rig, [[700.0, 500.0], left], [[650.0, 500.0], right])
    # A point 1 m ahead is found (the truth), finite.
    p = np.array([[10.0, -20.0, 1000.0]])
    left, right = cam.project(p), cam.project(p + [-120, 0, 0])
    points, epi = flexvi.triangulate(rig, left, right)
    assert np.allclose(points, p, atol=1e-6) and np.all(np.isfinite(epi)) and epi[0] < 1e-6


# --- Each image once ----------------------------------------------------------------------

def test_an_image_twice_is_refused_everywhere(synth_set, tmp_path):
    folder, _ = synth_set
    image = str(sorted(folder.glob("*.png"))[0])
    other = str(sorted(folder.glob("*.png"))[1])
    calls = [
        lambda: flexvi.detect([image] * 200, PATTERN, no_cache=True),
        lambda: flexvi.calibrate_camera([image, other, image], PATTERN, no_cache=True),
        lambda: flexvi.true_intrinsics([image, other, image], PATTERN, no_cache=True),
        lambda: flexvi.calibrate_handeye(images=[image, other, image], camera=flexvi.example_camera(),
                                         robot_poses=np.tile(np.eye(4), (3, 1, 1)), pattern=PATTERN),
        lambda: flexvi.calibrate_stereo(pattern=PATTERN, pairs=[(image, other), (other, image)]),
    ]
    for call in calls:
        with pytest.raises(flexvi.Error, match="same file"):
            call()
    # A copy under another name counts the same (identical contents), as on the command line.
    copy = tmp_path / "copy.png"
    copy.write_bytes(open(image, "rb").read())
    with pytest.raises(flexvi.Error, match="identical|same"):
        flexvi.detect([image, str(copy)], PATTERN, no_cache=True)
    (tmp_path / "list.txt").write_text(image + "\n" + image + "\n")
    code, _, err = run_cli("detect", "--images", tmp_path / "list.txt", "--pattern", PATTERN, check=False)
    assert code == 2 and "same file" in err  # the command line's refusal


# --- Wrong types and keywords: one line, the argument named ---------------------------------

def test_wrong_types_name_the_argument_and_the_type(tmp_path):
    cases = [
        (lambda: flexvi.calibrate_camera("x/*.png", 5),
         "calibrate_camera(): argument 'pattern' must be str or flexvi.Pattern, not int"),
        (lambda: flexvi.detect("x/*.png", PATTERN, threads="2"), "detect(): argument 'threads' must be int, not str"),
        (lambda: flexvi.synth_camera(tmp_path / "s", views=2.5), "synth_camera(): argument 'views' must be int, not float"),
        (lambda: flexvi.synth_camera(tmp_path / "s", blur="a"), "synth_camera(): argument 'blur' must be float, not str"),
        (lambda: flexvi.detect(5, PATTERN), "detect(): argument 'images' must be a glob, folder or list file"),
        (lambda: flexvi.detect(["a.png", 7], PATTERN), "detect(): argument 'images[1]' must be str or os.PathLike, not int"),
        (lambda: flexvi.synth_camera(3.5), "synth_camera(): argument 'out' must be str or os.PathLike, not float"),
        (lambda: flexvi.read_camera(None), "read_camera(): argument 'path' must be str or os.PathLike, not NoneType"),
        (lambda: flexvi.write_camera(tmp_path / "c.yaml", "cam.yaml"),
         "write_camera(): argument 'camera' must be flexvi.Camera or flexvi.CameraCalibration, not str"),
        (lambda: flexvi.undistort_maps(42), "undistort_maps(): argument 'camera' must be flexvi.Camera"),
        (lambda: flexvi.triangulate(1, [[0, 0]], [[0, 0]]), "triangulate(): argument 'stereo' must be flexvi.StereoRig"),
        (lambda: flexvi.calibrate_camera(object_points=[np.zeros((4, 3))], image_points=[np.zeros((4, 2))],
                                         image_size="big"),
         "calibrate_camera(): argument 'image_size' must be (width, height)"),
        (lambda: flexvi.calibrate_camera(object_points=3, image_points=[np.zeros((4, 2))], image_size=(10, 10)),
         "calibrate_camera(): argument 'object_points' must be a list of (N, 3) arrays"),
        (lambda: flexvi.calibrate_stereo(pattern=PATTERN, pairs=[("a.png",)]),
         "calibrate_stereo(): argument 'pairs[0]' must be a (left, right) pair of paths, not tuple"),
        (lambda: flexvi.detect("x/*.png", PATTERN, progress=5),
         "detect(): argument 'progress' must be callable(stage, done, total) or None, not int"),
        (lambda: flexvi.handeye_outliers(evaluate=[1]), "handeye_outliers(): argument 'evaluate[0]' must be str"),
        (lambda: flexvi.handeye_outliers(thresholds=["a"]),
         "handeye_outliers(): argument 'thresholds[0]' must be float, not str"),
        (lambda: flexvi.handeye_outliers(thresholds=1.0),
         "handeye_outliers(): argument 'thresholds' must be a list of float, not float"),
        (lambda: flexvi.render_target("eye"), "render_target(): argument 'T_camera_target' must be a 4x4 array of numbers"),
        (lambda: flexvi.render_target(np.eye(3)), "render_target(): argument 'T_camera_target' must be a 4x4 array of numbers, not of shape (3, 3)"),
        (lambda: flexvi.write_stereo(tmp_path / "s.yaml", flexvi.example_camera()),
         "write_stereo(): argument 'stereo' must be flexvi.StereoCalibration, not flexvi.Camera"),
        (lambda: flexvi.write_detections(tmp_path / "d.json", PATTERN, [1]),
         "write_detections(): argument 'detections[0]' must be flexvi.Detection, not int"),
        (lambda: flexvi.Camera("K", [0, 0, 0, 0], 10, 10), "Camera(): argument 'camera_matrix' must be a 3x3 array"),
        (lambda: flexvi.Pattern(9), "Pattern(): argument 'text' must be str, not int"),
        (lambda: flexvi.synth_camera(tmp_path / "s", seed=-1), "synth_camera(): argument 'seed' must be an integer in 0.."),
    ]
    for call, message in cases:
        with pytest.raises((TypeError, flexvi.Error)) as e:
            call()
        assert one_line(e).startswith(message), (one_line(e), message)
        assert isinstance(e.value, flexvi.Error) == ("integer in" in message), message
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("name", FUNCTIONS)
def test_every_typed_argument_of_every_function_names_a_wrong_type(name):
    for p in params_of(name):
        if p.type in ("object", "numpy.ndarray") or p.type.startswith("Callable"):
            continue  # converted by the module (test above)
        with pytest.raises(TypeError) as e:
            getattr(flexvi, name)(**{p.name: object()})
        assert one_line(e).startswith("%s(): argument '%s' must be " % (name, p.name)), one_line(e)


@pytest.mark.parametrize("name", FUNCTIONS)
def test_every_function_names_a_bad_keyword_and_the_valid_ones(name):
    with pytest.raises(TypeError) as e:
        getattr(flexvi, name)(no_such_option=1)
    text = one_line(e)
    assert text.startswith(name + "() got an unknown keyword argument 'no_such_option'")
    assert all(p.name in text for p in params_of(name))


def test_a_misspelt_keyword_is_named_with_the_nearest():
    with pytest.raises(TypeError) as e:
        flexvi.detect("x/*.png", patern=PATTERN)
    assert one_line(e).startswith("detect() got an unknown keyword argument 'patern' (did you mean 'pattern'?); "
                                  "its arguments are: images, pattern, detector, opencv_corners, min_corners")
    with pytest.raises(TypeError) as e:
        flexvi.synth_handeye(5)
    assert one_line(e).startswith("synth_handeye() takes at most 0 positional arguments")
    with pytest.raises(TypeError) as e:
        flexvi.triangulate(flexvi.example_camera())
    assert one_line(e) == "triangulate() is missing the required arguments 'left_points', 'right_points'"
    with pytest.raises(TypeError) as e:
        flexvi.Camera(np.eye(3), [0, 0, 0, 0], 10, heigth=10)
    assert "Camera() got an unknown keyword argument 'heigth' (did you mean 'height'?)" in one_line(e)


def test_valid_calls_are_unchanged(tmp_path):
    # numpy scalars, bools for ints, ints for floats, tuples for lists: as pybind11 takes them.
    s = flexvi.synth_handeye(poses=np.int64(6), rotation_noise=np.float32(0.05), translation_noise=1, seed=np.uint8(3))
    assert s["T_base_flange"].shape == (6, 4, 4)
    cam = flexvi.Camera(np.diag([1000.0, 1000.0, 1.0]) + [[0, 0, 320], [0, 0, 240], [0, 0, 0]], (0, 0, 0, 0, 0), 640, 480)
    assert cam.width == 640 and flexvi.Pattern(text=PATTERN).columns == 9
    rig = flexvi.StereoRig(cam, cam, np.eye(3), np.array([[-100.0], [0], [0]]))
    assert np.allclose(rig.T, [-100, 0, 0])


# --- A progress callback that raises ---------------------------------------------------------

def test_a_progress_callback_that_raises_stops_the_call_with_its_exception(synth_set):
    folder, _ = synth_set

    class Stop(Exception):
        pass

    def stop_at_bootstrap(stage, done, total):
        if stage == "bootstrap" and done >= 3:
            raise Stop("enough")

    with pytest.raises(Stop, match="enough"):
        flexvi.calibrate_camera(str(folder / "*.png"), PATTERN, no_cache=True, bootstrap_samples=200,
                                progress=stop_at_bootstrap)
    s = flexvi.synth_handeye(poses=12, seed=2)

    def stop(stage, done, total):
        raise KeyError(stage)

    with pytest.raises(KeyError):
        flexvi.handeye_outliers(s["T_base_flange"], s["T_camera_target"], progress=stop)


# --- Warnings through warnings.warn ----------------------------------------------------------

def test_warning_is_a_user_warning():
    assert issubclass(flexvi.Warning, UserWarning) and flexvi.Warning is not Warning
    namespace = {}
    exec("from flexvi import *", namespace)
    assert "Warning" not in namespace and "calibrate_camera" in namespace and "Error" in namespace


def test_inverted_camera_poses_warn(recwarn):
    s = flexvi.synth_handeye(poses=20, seed=3)
    inverted = np.linalg.inv(s["T_camera_target"])
    he = flexvi.calibrate_handeye(s["T_base_flange"], inverted, bootstrap=0)
    # Clearly wrong (the truth's Var_sum is under 1 mm^2) and said so, as on the command line.
    assert he.translation_variance_sum > 1000
    issued = [w for w in recwarn if issubclass(w.category, flexvi.Warning)]
    assert issued and [str(w.message) for w in issued] == he.warnings
    assert any("inverted" in str(w.message) for w in issued)
    assert issued[0].filename == __file__  # the caller's line, not flexvi's
    # A good set warns of nothing.
    recwarn.clear()
    flexvi.calibrate_handeye(s["T_base_flange"], s["T_camera_target"], bootstrap=0)
    assert not [w for w in recwarn if issubclass(w.category, flexvi.Warning)]


def test_coverage_warnings_are_issued_and_in_warnings():
    # Views from project_views keep the board in the middle: no corner near the borders.
    cam = flexvi.example_camera()
    obj, img = flexvi.project_views(cam, PATTERN, count=12, noise_px=0.1, seed=4)
    with pytest.warns(flexvi.Warning) as record:
        cal = flexvi.calibrate_camera(object_points=obj, image_points=img, image_size=(cam.width, cam.height),
                                      bootstrap_samples=10)
    assert cal.coverage["warnings"], "the case needs a coverage warning"
    messages = [str(w.message) for w in record if issubclass(w.category, flexvi.Warning)]
    assert messages == cal.warnings
    assert all(w in cal.warnings for w in cal.coverage["warnings"])
    # As errors when asked (warnings filter), the call raises it.
    with warnings.catch_warnings():
        warnings.simplefilter("error", flexvi.Warning)
        with pytest.raises(flexvi.Warning):
            flexvi.calibrate_camera(object_points=obj, image_points=img, image_size=(cam.width, cam.height),
                                    bootstrap_samples=10)


# --- Attack round 3 (issue 24) -----------------------------------------------------------------

class _HugeList:
    """A list of 10**7 numbers that fails the test when an item is read: the length is
    checked before any item is converted (range(10**7) took 7 s to convert)."""

    def __len__(self):
        return 10 ** 7

    def __getitem__(self, i):
        raise AssertionError("an item was converted before the length was checked")

    def __iter__(self):
        raise AssertionError("an item was converted before the length was checked")


def test_thresholds_length_is_checked_before_conversion():
    for huge in (_HugeList(), range(10 ** 7)):
        with pytest.raises(flexvi.Error) as e:
            flexvi.handeye_outliers(poses="unused.json", thresholds=huge)
        assert one_line(e) == ("handeye_outliers(): argument 'thresholds' holds 10000000 values; the limit is 1000 "
                               "(each one is a hand-eye solve, as the command line's --thresholds)")


def test_glog_is_silenced_in_the_module():
    # Ceres logs through glog; before the module set it up, a solver's "E... Terminating:"
    # lines and "WARNING: Logging before InitGoogleLogging()" reached Python's stderr. The
    # module leaves only fatal lines (an abort) to glog, as the command line its own.
    import ctypes
    libs = [l.split()[-1] for l in open("/proc/self/maps") if "libglog" in l]
    assert libs, "glog is not loaded with the module"
    glog = ctypes.CDLL(libs[0])
    minloglevel = ctypes.c_int.in_dll(glog, "_ZN3fLI17FLAGS_minloglevelE").value
    assert minloglevel >= 3, minloglevel  # GLOG_FATAL
