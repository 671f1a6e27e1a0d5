// The Python module `flexvi` (its compiled part, flexvi._flexvi): the library's pipeline
// with numpy arrays in and out. Every long call releases the GIL and runs on a worker
// thread while the calling thread watches for Ctrl-C (PyErr_CheckSignals under the GIL);
// progress callbacks are Python callables, called with the GIL held, one at a time.
// Errors are flexvi.Error (a ValueError) with the command line's text.
#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <filesystem>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <glog/logging.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "flexvi/calib/image_set_checks.h"
#include "flexvi/calib/mono_calibration.h"
#include "flexvi/calib/stereo_calibration.h"
#include "flexvi/calib/stereo_geometry.h"
#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/image/image_header.h"
#include "flexvi/core/output_set.h"
#include "flexvi/core/text.h"
#include "flexvi/experiments/handeye_outliers.h"
#include "flexvi/experiments/stereo_repeatability.h"
#include "flexvi/experiments/true_intrinsics.h"
#include "flexvi/handeye/calibrate_handeye.h"
#include "flexvi/handeye/pose_set.h"
#include "flexvi/core/finite_check.h"
#include "flexvi/image/image_codec.h"
#include "flexvi/io/calibration_json.h"
#include "flexvi/io/camera_yaml.h"
#include "flexvi/io/experiment_json.h"
#include "flexvi/io/handeye_yaml.h"
#include "flexvi/io/point_csv.h"
#include "flexvi/io/stereo_yaml.h"
#include "flexvi/ops/calibrate_camera.h"
#include "flexvi/ops/calibrate_camera_json.h"
#include "flexvi/ops/calibrate_stereo.h"
#include "flexvi/ops/detection.h"
#include "flexvi/pipeline/camera_pipeline.h"
#include "flexvi/pipeline/handeye_calibration.h"
#include "flexvi/pipeline/image_sets.h"
#include "flexvi/calib/locate.h"
#include "flexvi/calib/remap.h"
#include "flexvi/pipeline/stereo_pipeline.h"
#include "flexvi/experiments/true_intrinsics_experiment.h"
#include "flexvi/ops/check_stereo.h"
#include "flexvi/ops/check_stereo_json.h"
#include "flexvi/ops/detect.h"
#include "flexvi/ops/locate.h"
#include "flexvi/ops/locate_json.h"
#include "flexvi/ops/remap_images.h"
#include "flexvi/ops/triangulate.h"
#include "flexvi/synth/handeye_poses.h"
#include "flexvi/synth/projected_views.h"
#include "flexvi/synth/render.h"
#include "flexvi/target/detect.h"
#include "flexvi/target/pattern.h"
#include "option_kwargs.h"

namespace py = pybind11;
using namespace py::literals;

namespace flexvi::python {

namespace {

// ---------------------------------------------------------------------------------------
// Long calls: GIL released, work on a worker thread, Ctrl-C and callback errors abort it.

// Thrown inside the library's progress path to stop a call; never leaves this module.
struct Aborted {};

class LongCall {
 public:
  explicit LongCall(py::object progress) : progress_(std::move(progress)) {
    if (!progress_.is_none() && !PyCallable_Check(progress_.ptr()))
      throw py::type_error(std::string("argument 'progress' must be callable(stage, done, total) or None, not ") +
                           Py_TYPE(progress_.ptr())->tp_name);
  }

  // The progress function handed to the library. Aborts (throws) once Ctrl-C was pressed
  // or the Python callback raised.
  ProgressFn Progress() {
    return [this](const std::string& stage, size_t done, size_t total) {
      if (aborted_) throw Aborted();
      if (progress_.is_none()) return;
      py::gil_scoped_acquire gil;
      if (aborted_) throw Aborted();
      try {
        progress_(stage, done, total);
      } catch (py::error_already_set& e) {
        Fail(std::move(e));
        throw Aborted();
      }
    };
  }

  // Runs `work` with the GIL released; returns its value or raises (Python error of the
  // callback or Ctrl-C first, else the library's exception, translated by pybind11).
  template <typename F>
  auto Run(F&& work) -> decltype(work()) {
    using R = decltype(work());
    std::optional<R> result;
    std::exception_ptr error;
    bool finished = false;
    std::mutex mutex;
    std::condition_variable cv;
    {
      py::gil_scoped_release release;
      std::thread worker([&]() {
        try {
          result.emplace(work());
        } catch (const Aborted&) {
        } catch (...) {
          error = std::current_exception();
        }
        std::lock_guard<std::mutex> lock(mutex);
        finished = true;
        cv.notify_all();
      });
      std::unique_lock<std::mutex> lock(mutex);
      while (!cv.wait_for(lock, std::chrono::milliseconds(50), [&] { return finished; })) {
        lock.unlock();
        {
          py::gil_scoped_acquire gil;
          if (!aborted_ && PyErr_CheckSignals() != 0) Fail(py::error_already_set());
        }
        lock.lock();
      }
      lock.unlock();
      worker.join();
    }
    if (python_error_) throw *python_error_;
    if (error) std::rethrow_exception(error);
    if (!result) throw Error("the call was stopped");
    return std::move(*result);
  }

 private:
  void Fail(py::error_already_set e) {
    std::lock_guard<std::mutex> lock(error_mutex_);
    if (!python_error_) python_error_.emplace(std::move(e));
    aborted_ = true;
  }
  py::object progress_;
  std::atomic<bool> aborted_{false};
  std::mutex error_mutex_;
  std::optional<py::error_already_set> python_error_;
};

// ---------------------------------------------------------------------------------------
// Conversions. An argument of the wrong type is a TypeError naming it and the types it
// takes ("argument 'pattern' must be str or flexvi.Pattern, not int"); flexvi/_arguments.py
// puts the function's name first.

std::string TypeNameOf(const py::handle& h) {
  std::string name = Py_TYPE(h.ptr())->tp_name;
  if (name.rfind("flexvi._flexvi.", 0) == 0) name = "flexvi." + name.substr(15);
  return name;
}

[[noreturn]] void WrongType(const std::string& name, const std::string& expected, const py::handle& h) {
  throw py::type_error("argument '" + name + "' must be " + expected + ", not " + TypeNameOf(h));
}

bool IsPath(const py::handle& h) {
  return py::isinstance<py::str>(h) || py::isinstance<py::bytes>(h) || py::hasattr(h, "__fspath__");
}

std::string PathText(const py::handle& h, const std::string& name) {
  if (!IsPath(h)) WrongType(name, "str or os.PathLike", h);
  const std::string path = py::str(py::module_::import("os").attr("fsdecode")(h));
  // The C library would end the name at a NUL: another file than the one given.
  Require(path.find('\0') == std::string::npos, name + " holds a NUL character: give a file name without one");
  return path;
}

// The bound named in the message: "views must be in 1..10000 (as the command line's
// --views), not 1000000".
std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.15g", v);
  return buf;
}

void RequireIn(const std::string& name, double value, double lo, double hi, const std::string& cli = "") {
  Require(value >= lo && value <= hi, name + " must be in " + Num(lo) + ".." + Num(hi) +
                                          (cli.empty() ? "" : " (as the command line's " + cli + ")") + ", not " +
                                          Num(value));
}

void RequireFinite(const std::string& name, double value) {
  Require(std::isfinite(value), name + " must be a finite number, not " + Num(value));
}

// A unit as pose files state it: a short word of letters (it reaches files and scripts).
void RequireUnitWord(const std::string& unit, const std::string& name) {
  bool word = !unit.empty() && unit.size() <= 16;
  for (char c : unit) word = word && std::isalpha(static_cast<unsigned char>(c));
  Require(word, name + " " + Quote(unit) + " is not a unit name (letters, e.g. mm)");
}

// An image set: a glob, folder or list file (as the CLI's --images), or a sequence of paths,
// each image once (as the command line: core/files.h RequireDistinctImages).
std::vector<std::string> ImageFiles(const py::object& images, const char* what = "images") {
  Require(!images.is_none(), std::string("give ") + what + " (a glob, folder, list file or a list of paths)");
  if (IsPath(images)) return ExpandImageSet(PathText(images, what));
  if (!py::isinstance<py::iterable>(images) || py::isinstance<py::dict>(images))
    WrongType(what, "a glob, folder or list file (str or os.PathLike) or a list of paths", images);
  std::vector<std::string> out;
  for (const py::handle& h : images) out.push_back(PathText(h, std::string(what) + "[" + std::to_string(out.size()) + "]"));
  for (const auto& p : out) {
    Require(FileExists(p), "image " + Quote(p) + " does not exist");
    RequireUtf8FileName(p);
  }
  Require(!out.empty(), std::string("the list of ") + what + " is empty");
  RequireDistinctImages(out);
  return out;
}

std::string OptionalPath(const py::object& o, const std::string& name) { return o.is_none() ? "" : PathText(o, name); }

Pattern PatternOf(const py::object& pattern) {
  Require(!pattern.is_none(), "give pattern, e.g. 'chessboard:9x7:20' (there is no default board)");
  if (py::isinstance<Pattern>(pattern)) return pattern.cast<Pattern>();
  if (!py::isinstance<py::str>(pattern)) WrongType("pattern", "str or flexvi.Pattern", pattern);
  return Pattern::Parse(pattern.cast<std::string>());
}

// The host's detection options of a call (python/option_kwargs.h kHostDetectionOptions):
// cache, no_cache, threads, as the command line's --cache, --no-cache, --threads.
void ReadHostDetectionOptions(const py::kwargs& kwargs, ops::DetectionRequest* d) {
  if (kwargs.contains("cache") && !kwargs["cache"].is_none()) d->cache = PathText(kwargs["cache"], "cache");
  if (kwargs.contains("no_cache")) d->no_cache = kwargs["no_cache"].cast<bool>();
  if (kwargs.contains("threads")) d->threads = kwargs["threads"].cast<int>();
}

// The detection request of a call's keyword arguments: the table's options (detector,
// opencv_corners, min_corners, read as the command line's flags) and the host's.
// `extra` are the function's own keywords besides.
ops::DetectionRequest DetectionOf(const py::kwargs& kwargs, std::set<std::string> extra) {
  ops::DetectionRequest d;
  extra.insert(kHostDetectionOptions.begin(), kHostDetectionOptions.end());
  ReadKwargs(kwargs, &d, extra);
  ReadHostDetectionOptions(kwargs, &d);
  d.Check();
  return d;
}

// The detector of the functions whose keywords are still their own (not yet a Request's):
// mapped by ops::DetectionRequest, as every front end's.
DetectorOptions DetectorOf(const std::string& detector, const py::object& cache, bool no_cache, bool opencv_corners,
                           int threads) {
  ops::DetectionRequest d;
  d.detector = detector;
  d.cache = cache.is_none() ? "" : PathText(cache, "cache");
  d.no_cache = no_cache;
  d.opencv_corners = opencv_corners;
  d.threads = threads;
  return d.ToDetectorOptions();
}

py::object ProgressArgument(const py::kwargs& kwargs) {
  return kwargs.contains("progress") ? py::reinterpret_borrow<py::object>(kwargs["progress"]) : py::none();
}

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::vector<Rigid3> PosesOf(const py::object& poses, const char* name) {
  const Array a = Array::ensure(poses);
  Require(a && a.ndim() == 3 && a.shape(1) == 4 && a.shape(2) == 4,
          std::string(name) + " must be an (N, 4, 4) array of homogeneous transforms");
  std::vector<Rigid3> out;
  const auto r = a.unchecked<3>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) {
    Eigen::Matrix4d m;
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) m(j, k) = r(i, j, k);
    try {
      out.push_back(Rigid3::FromMatrix(m));
    } catch (const Error& e) {
      throw Error(std::string(name) + "[" + std::to_string(i) + "]: " + e.what());
    }
    // As a pose file's (handeye/pose_set.cc): a translation over 1e9 is a unit or layout mistake.
    Require(out.back().translation().cwiseAbs().maxCoeff() <= 1e9,
            std::string(name) + "[" + std::to_string(i) + "]: a translation over 1e9: check the units and the layout");
  }
  return out;
}

py::array_t<double> PosesArray(const std::vector<Rigid3>& poses) {
  py::array_t<double> out({static_cast<py::ssize_t>(poses.size()), py::ssize_t{4}, py::ssize_t{4}});
  auto w = out.mutable_unchecked<3>();
  for (size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Matrix4d m = poses[i].Matrix();
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) w(i, j, k) = m(j, k);
  }
  return out;
}

template <int D>
std::vector<Eigen::Matrix<double, D, 1>> PointsOf(const py::handle& h, const std::string& name) {
  const Array a = Array::ensure(h);
  Require(a && a.ndim() == 2 && a.shape(1) == D,
          name + " must be an (N, " + std::to_string(D) + ") array");
  std::vector<Eigen::Matrix<double, D, 1>> out(a.shape(0));
  const auto r = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    for (int k = 0; k < D; ++k) {
      out[i][k] = r(i, k);
      Require(std::isfinite(out[i][k]), name + " holds NaN or infinity");
    }
  return out;
}

// A list of (N, D) arrays, or one (V, N, D) array.
template <int D>
std::vector<std::vector<Eigen::Matrix<double, D, 1>>> PointSetsOf(const py::object& o, const std::string& name) {
  Require(!o.is_none(), "give " + name);
  if (!py::isinstance<py::iterable>(o) || IsPath(o))
    WrongType(name, "a list of (N, " + std::to_string(D) + ") arrays or one (V, N, " + std::to_string(D) + ") array", o);
  std::vector<std::vector<Eigen::Matrix<double, D, 1>>> out;
  int i = 0;
  for (const py::handle& h : o) out.push_back(PointsOf<D>(h, name + "[" + std::to_string(i++) + "]"));
  return out;
}

template <int D>
py::array_t<double> PointsArray(const std::vector<Eigen::Matrix<double, D, 1>>& p) {
  py::array_t<double> out({static_cast<py::ssize_t>(p.size()), static_cast<py::ssize_t>(D)});
  auto w = out.mutable_unchecked<2>();
  for (size_t i = 0; i < p.size(); ++i)
    for (int k = 0; k < D; ++k) w(i, k) = p[i][k];
  return out;
}

py::object StdDevDict(const IntrinsicsStdDev& sd, int count) {
  py::dict d;
  for (int i = 0; i < count; ++i) {
    if (sd.status[i] == StdDevStatus::kEstimated) {
      d[IntrinsicNames()[i]] = sd.value[i];
    } else {
      d[IntrinsicNames()[i]] = StdDevStatusName(sd.status[i]);
    }
  }
  return d;
}

py::object HandEyeStdDevDict(const HandEyeStdDev& s) {
  if (!s.available) return py::none();
  return py::dict("translation"_a = s.translation, "rotation_deg"_a = s.rotation_deg, "method"_a = s.method);
}

// A camera given in Python, checked as a camera file is (io/camera_yaml.cc): image sizes in
// 1..kMaxImageSide, a camera matrix [[fx 0 cx] [0 fy cy] [0 0 1]] with 0 < f < 1e7 and
// |c| < 1e7, distortion coefficients under 1e6, all finite.
Camera CheckedCamera(const Eigen::Matrix3d& k, const std::vector<double>& d, int width, int height) {
  Require(width >= 1 && height >= 1 && width <= kMaxImageSide && height <= kMaxImageSide,
          "width and height must be in 1.." + std::to_string(kMaxImageSide) + ", not " + std::to_string(width) + " x " +
              std::to_string(height));
  Require(k.allFinite(), "camera_matrix holds NaN or infinity");
  Require(k(1, 0) == 0 && k(2, 0) == 0 && k(2, 1) == 0 && k(2, 2) == 1,
          "camera_matrix is not a camera matrix (its last row must be 0 0 1, below the diagonal 0)");
  Require(std::abs(k(0, 1)) <= 1e-6 * std::abs(k(0, 0)), "camera_matrix has a skew (row 0, column 1); flexvi's camera model has none");
  Require(k(0, 0) >= 1 && k(1, 1) >= 1 && k(0, 0) < 1e7 && k(1, 1) < 1e7 && std::abs(k(0, 2)) < 1e7 && std::abs(k(1, 2)) < 1e7,
          "camera_matrix has a focal length under 1 pixel or entries over 1e7 pixels");
  Require(d.size() == 4 || d.size() == 5 || d.size() == 8, "dist_coeffs must have 4, 5 or 8 entries");
  for (double c : d) Require(std::isfinite(c) && std::abs(c) < 1e6, "dist_coeffs must be finite numbers under 1e6");
  return Camera::FromOpenCV(width, height, k, d);
}

Camera CameraOf(const py::object& o, const char* what) {
  Require(!o.is_none(), std::string("give ") + what + " (a flexvi.Camera or an OpenCV YAML camera file)");
  if (py::isinstance<Camera>(o)) return o.cast<Camera>();
  if (py::isinstance<ops::CalibrateCameraResult>(o)) return o.cast<const ops::CalibrateCameraResult&>().run.result.camera;
  if (!IsPath(o)) WrongType(what, "flexvi.Camera, flexvi.CameraCalibration or a camera file (str or os.PathLike)", o);
  return ReadOpenCVCamera(PathText(o, what));
}

// A ROS camera_name goes into YAML unquoted: a plain name only.
void RequireRosName(const std::string& name) {
  bool plain = !name.empty() && name.size() <= 64;
  for (char c : name) plain = plain && (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '/' || c == '.');
  Require(plain, "camera_name " + Quote(name) + " must be 1..64 letters, digits, '_', '-', '/' or '.'");
}

// Maps and rendered images are the camera's size: at most an image's (kMaxImagePixels, the
// largest image flexvi reads), so that a camera of 100000 x 100000 does not allocate 80 GB.
void RequireMapSize(const Camera& c) { RequireMapSizeWithinLimit(c, "the camera"); }

// A rig's baseline as the stereo file's (io/stereo_yaml.cc): finite, not zero, under 1e9.
void RequireBaseline(const Eigen::Vector3d& t) {
  Require(t.allFinite() && t.norm() > 0 && t.norm() < 1e9,
          "T (the baseline) must be finite, not zero and under 1e9: a stereo rig needs two cameras apart");
}

StereoRig RigOf(const py::object& o, std::string* unit = nullptr) {
  Require(!o.is_none(), "give stereo (a flexvi.StereoRig, a stereo calibration or a stereo YAML file)");
  if (py::isinstance<StereoRig>(o)) return o.cast<StereoRig>();
  if (py::isinstance<StereoCalibrationRun>(o)) {
    const auto& run = o.cast<const StereoCalibrationRun&>();
    if (unit) *unit = run.pattern.unit;
    return run.Rig();
  }
  if (!IsPath(o)) WrongType("stereo", "flexvi.StereoRig, flexvi.StereoCalibration or a stereo file (str or os.PathLike)", o);
  return ReadStereoRig(PathText(o, "stereo"), unit);
}

void WriteText(const py::object& path, const std::string& text) {
  OutputSet outputs;
  const std::string p = PathText(path, "path");
  outputs.AddFile(p);
  outputs.Write(p, text);
  outputs.Commit();
}

// ---------------------------------------------------------------------------------------
// Results held for Python.

// The results held for Python are the operations' results (ops/calibrate_camera.h) and the
// library's runs (pipeline/stereo_pipeline.h), which the command line prints.
using CameraCalibration = ops::CalibrateCameraResult;
using StereoCalibration = StereoCalibrationRun;

int NumParamsOf(const MonoCalibrationResult& r) { return 4 + NumDistortionCoefficients(r.camera.model()); }

py::list ViewsList(const MonoCalibrationResult& r) {
  py::list views;
  for (const auto& v : r.views)
    views.append(py::dict("file"_a = v.file, "rms_px"_a = v.rms_px, "points_used"_a = v.points_used,
                          "points_rejected"_a = v.points_rejected, "flagged"_a = v.flagged,
                          "flag_reason"_a = v.flag_reason, "T_camera_target"_a = v.T_camera_target.Matrix()));
  return views;
}

py::dict CoverageDict(const ImageCoverage& c) {
  return py::dict("cells_covered"_a = c.cells_covered, "corners_x"_a = py::make_tuple(c.min_x, c.max_x),
                  "corners_y"_a = py::make_tuple(c.min_y, c.max_y), "warnings"_a = c.warnings);
}

// Every warning of a result is the command line's list (io/calibration_json.h: its JSON's
// `warnings`); flexvi/_arguments.py issues each through warnings.warn (flexvi.Warning).
std::vector<std::string> AllWarnings(const StereoCalibration& s) { return StereoRunWarnings(s); }

std::pair<int, int> ImageSizeOf(const py::object& size) {
  Require(!size.is_none(), "give image_size=(width, height) with point arrays");
  std::pair<int, int> wh;
  try {
    wh = size.cast<std::pair<int, int>>();
  } catch (const py::cast_error&) {
    WrongType("image_size", "(width, height), two ints", size);
  }
  Require(wh.first > 0 && wh.second > 0 && wh.first <= kMaxImageSide && wh.second <= kMaxImageSide,
          "image_size must be two positive sizes (width, height)");
  return wh;
}

Pattern ArraysPattern(const py::object& pattern) {
  if (!pattern.is_none()) return PatternOf(pattern);
  Pattern p;  // no board named: the files record 0 x 0 points
  p.columns = p.rows = 0;
  return p;
}

// ---------------------------------------------------------------------------------------

py::dict TableDict(const std::vector<std::string>& names, const std::vector<std::vector<double>>& rows) {
  py::dict d;
  for (size_t c = 0; c < names.size(); ++c) {
    py::array_t<double> col(static_cast<py::ssize_t>(rows.size()));
    auto w = col.mutable_unchecked<1>();
    for (size_t r = 0; r < rows.size(); ++r) w(r) = rows[r][c];
    d[py::str(names[c])] = col;
  }
  return d;
}

// A result's JSON (ops' ToJson) as Python's dict: json.loads of the command line's --json text.
py::object JsonToPython(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(FiniteJsonText(j)); }

}  // namespace

}  // namespace flexvi::python

PYBIND11_MODULE(_flexvi, m) {
  using namespace flexvi;
  using namespace flexvi::python;
  m.doc() = "flexvi: calibration of cameras, stereo rigs and hand-eye setups, with honest uncertainties.";
  // Ceres logs through glog, which before InitGoogleLogging writes everything to stderr
  // ("WARNING: Logging before InitGoogleLogging()", a solver's "E... Terminating: ..."):
  // not for the user, as on the command line (apps/flexvi/main.cc); flexvi reports problems
  // in its results and exceptions. Only a fatal line (an abort) is left to glog.
  if (!google::IsGoogleLoggingInitialized()) google::InitGoogleLogging("flexvi");
  FLAGS_minloglevel = google::GLOG_FATAL;
  FLAGS_logtostderr = true;

  static py::exception<Error> error(m, "Error", PyExc_ValueError);
  error.doc() = "Bad input or a problem with the data: the text is the command line's error line.";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      PyErr_SetString(error.ptr(), e.what());
    } catch (const cv::Exception& e) {
      PyErr_SetString(error.ptr(), ("OpenCV could not process the input (" + ShortReason(e.err) + ")").c_str());
    } catch (const std::filesystem::filesystem_error& e) {
      PyErr_SetString(error.ptr(), ShortReason(e.what(), 200).c_str());
    }
  });

  // --- Pattern -------------------------------------------------------------------------
  py::class_<Pattern>(m, "Pattern", "A calibration target: kind, points per row and column, spacing and unit.")
      .def(py::init(&Pattern::Parse), "text"_a,
           "Parses 'kind:COLSxROWS:SPACING[unit]', e.g. 'chessboard:9x7:20' (inner corners, 20 mm).")
      .def_property_readonly("kind", &Pattern::KindName)
      .def_readonly("columns", &Pattern::columns)
      .def_readonly("rows", &Pattern::rows)
      .def_readonly("spacing", &Pattern::spacing)
      .def_readonly("unit", &Pattern::unit)
      .def("points", [](const Pattern& p) { return PointsArray<3>(p.Points()); },
           "The target's points in the target frame, (N, 3), in the pattern's unit.")
      .def("__str__", &Pattern::ToString)
      .def("__repr__", [](const Pattern& p) { return "flexvi.Pattern('" + p.ToString() + "')"; });

  // --- Camera --------------------------------------------------------------------------
  py::class_<Camera>(m, "Camera", "Pinhole camera with OpenCV's distortion model (docs/conventions.md).")
      .def(py::init(&CheckedCamera),
           "camera_matrix"_a, "dist_coeffs"_a, "width"_a, "height"_a,
           "From a 3x3 camera matrix, OpenCV's distortion vector (4, 5 or 8) and the image size.")
      .def_property_readonly("camera_matrix", &Camera::CameraMatrix, "3x3 ndarray [[fx 0 cx] [0 fy cy] [0 0 1]]")
      .def_property_readonly("dist_coeffs", [](const Camera& c) { return py::array(py::cast(c.Distortion())); },
                             "OpenCV's distortion vector (k1 k2 p1 p2 k3 [k4 k5 k6])")
      .def_property_readonly("width", &Camera::width)
      .def_property_readonly("height", &Camera::height)
      .def_property_readonly("model", [](const Camera& c) { return DistortionModelName(c.model()); })
      .def_property_readonly("params", [](const Camera& c) {
        py::dict d;
        for (int i = 0; i < 4 + NumDistortionCoefficients(c.model()); ++i) d[IntrinsicNames()[i]] = c.params()[i];
        return d;
      }, "fx fy cx cy k1 ... by name")
      .def("project", [](const Camera& c, const py::object& points) {
             std::vector<Eigen::Vector2d> out;
             for (const auto& p : PointsOf<3>(points, "points")) {
               Require(p.z() > 0, "points must lie in front of the camera (z > 0)");
               out.push_back(c.Project(p));
               Require(out.back().allFinite(), "points[" + std::to_string(out.size() - 1) + "] projects to no finite pixel");
             }
             return PointsArray<2>(out);
           }, "points"_a, "Pixels (N, 2) of camera-frame points (N, 3), as cv::projectPoints.")
      .def("unproject", [](const Camera& c, const py::object& pixels) {
             std::vector<Eigen::Vector2d> out;
             for (const auto& p : PointsOf<2>(pixels, "pixels")) {
               out.push_back(c.Unproject(p));
               Require(out.back().allFinite(), "pixels[" + std::to_string(out.size() - 1) + "] has no finite undistorted point");
             }
             return PointsArray<2>(out);
           }, "pixels"_a, "Normalised image points (x, y) at z = 1 of pixels (N, 2): distortion removed.")
      .def("__repr__", [](const Camera& c) {
        char buf[160];
        std::snprintf(buf, sizeof(buf), "flexvi.Camera(%dx%d, fx=%.3f, fy=%.3f, cx=%.3f, cy=%.3f, %s)", c.width(),
                      c.height(), c.fx(), c.fy(), c.cx(), c.cy(), DistortionModelName(c.model()).c_str());
        return std::string(buf);
      });
  m.def("example_camera", &ExampleCamera, "The synthetic sets' camera (1360 x 1024, f about 2600 px).");

  // --- Detection -----------------------------------------------------------------------
  py::class_<Detection>(m, "Detection", "The target's points found in one image (canonical numbering).")
      .def_readonly("file", &Detection::file)
      .def_readonly("width", &Detection::width)
      .def_readonly("height", &Detection::height)
      .def_readonly("found", &Detection::found)
      .def_readonly("reason", &Detection::reason, "why not found (empty when found)")
      .def_property_readonly("points", [](const Detection& d) { return PointsArray<2>(d.points); },
                             "(N, 2) pixels; point i is pattern.points()[i]")
      .def("__repr__", [](const Detection& d) {
        return "flexvi.Detection('" + d.file + "', " + (d.found ? std::to_string(d.points.size()) + " points" : "not found: " + d.reason) + ")";
      });

  {
    // The keywords are ops::DetectRequest's: the signature line is printed from its table.
    py::options signatures;
    signatures.disable_function_signatures();
    const std::string doc = "detect(images: object, pattern: object, *, " +
                            SignatureOf<ops::DetectRequest>({"images", "pattern"}) +
                            ", progress: object = None) -> list[flexvi._flexvi.Detection]\n\n" +
                            R"(Detects the pattern in every image (as `flexvi detect`).

images: a glob ('shots/*.png'), a folder, a list file (.txt) or a list of paths.
pattern: 'chessboard:9x7:20' or a flexvi.Pattern.
Options are the command line's, with '-' as '_' (docs/options.md): detector, opencv_corners,
min_corners, cache, no_cache, threads.
progress: callable(stage, done, total), called as images complete.
Returns a list of flexvi.Detection in file order. Raises flexvi.Error when no image shows it.)";
    m.def("detect",
          [](const py::object& images, const py::object& pattern, const py::kwargs& kwargs) {
            ops::DetectRequest r;
            r.detection = DetectionOf(kwargs, {"progress"});
            const Pattern p = PatternOf(pattern);
            const auto files = ImageFiles(images);
            LongCall call(ProgressArgument(kwargs));
            auto pf = call.Progress();
            return call.Run([&] { return ops::Run(r, p, files, pf).detections; });
          },
          "images"_a, "pattern"_a, doc.c_str());
  }

  // --- Camera calibration --------------------------------------------------------------
  py::class_<CameraCalibration>(m, "CameraCalibration", "The result of calibrate_camera.")
      .def_property_readonly("camera", [](const CameraCalibration& c) { return c.run.result.camera; })
      .def_property_readonly("camera_matrix", [](const CameraCalibration& c) { return c.run.result.camera.CameraMatrix(); })
      .def_property_readonly("dist_coeffs", [](const CameraCalibration& c) { return py::array(py::cast(c.run.result.camera.Distortion())); })
      .def_property_readonly("image_size", [](const CameraCalibration& c) { return py::make_tuple(c.run.result.camera.width(), c.run.result.camera.height()); })
      .def_property_readonly("rms", [](const CameraCalibration& c) { return c.run.result.rms_px; }, "RMS reprojection error, px (OpenCV's)")
      .def_property_readonly("std_dev", [](const CameraCalibration& c) { return StdDevDict(c.run.result.StdDev(), NumParamsOf(c.run.result)); },
                             "std devs by name (fx fy cx cy k1 ...), or the reason there is none")
      .def_property_readonly("std_dev_covariance", [](const CameraCalibration& c) { return StdDevDict(c.run.result.StdDevCovariance(), NumParamsOf(c.run.result)); })
      .def_property_readonly("std_dev_method", [](const CameraCalibration& c) { return c.run.result.std_dev_method; })
      .def_property_readonly("views", [](const CameraCalibration& c) { return ViewsList(c.run.result); },
                             "per view: file, rms_px, points_used, points_rejected, flagged, T_camera_target")
      .def_property_readonly("views_rejected", [](const CameraCalibration& c) { return c.run.skipped; },
                             "(file, reason) of the images without the target")
      .def_property_readonly("rejected_corners", [](const CameraCalibration& c) {
        py::list l;
        for (const auto& p : c.run.result.rejected_points)
          l.append(py::dict("view"_a = p.view, "point"_a = p.point, "residual_px"_a = p.residual_px));
        return l;
      })
      .def_property_readonly("board_warp", [](const CameraCalibration& c) -> py::object {
        if (!c.run.result.board_warp_estimated) return py::none();
        return py::cast(c.run.result.board_warp);
      }, "w0, w1 of the board's bow (pattern unit), None when not modelled")
      .def_property_readonly("points_used", [](const CameraCalibration& c) { return c.run.result.points_used; })
      .def_property_readonly("converged", [](const CameraCalibration& c) { return c.run.result.converged; })
      .def_property_readonly("warnings", [](const CameraCalibration& c) { return c.warnings; },
                             "every warning, as the command line prints them: coverage, mixed cameras, the calibration's")
      .def_property_readonly("coverage", [](const CameraCalibration& c) { return CoverageDict(c.run.coverage); })
      .def_property_readonly("pattern", [](const CameraCalibration& c) { return c.run.pattern; })
      .def("to_yaml", [](const CameraCalibration& c) { return CameraCalibrationToOpenCVYaml(c.run.result, c.run.pattern); },
           "The OpenCV YAML text that `calibrate camera -o` writes.")
      .def("to_json", [](const CameraCalibration& c) { return FiniteJsonText(ops::ToJson(c)); },
           "The JSON text of `calibrate camera --json` (ops/calibrate_camera_json.h: the one implementation).")
      .def_property_readonly("mixed_cameras", [](const CameraCalibration& c) {
        return py::dict("checked"_a = c.run.mixed.checked, "groups"_a = c.run.mixed.groups, "looks_mixed"_a = c.run.mixed.looks_mixed,
                        "warning"_a = c.run.mixed.warning);
      }, "whether the images look like two cameras' (file-name groups compared)")
      .def("__repr__", [](const CameraCalibration& c) {
        char buf[200];
        std::snprintf(buf, sizeof(buf), "flexvi.CameraCalibration(rms=%.4f px, %zu views, fx=%.3f, fy=%.3f, cx=%.3f, cy=%.3f)",
                      c.run.result.rms_px, c.run.result.views.size(), c.run.result.camera.fx(), c.run.result.camera.fy(),
                      c.run.result.camera.cx(), c.run.result.camera.cy());
        return std::string(buf);
      });

  {
    // The keywords are ops::CalibrateCameraRequest's: the signature line is printed from its table.
    py::options signatures;
    signatures.disable_function_signatures();
    const std::string doc =
        "calibrate_camera(images: object = None, pattern: object = None, *, object_points: object = None, "
        "image_points: object = None, image_size: object = None, " +
        SignatureOf<ops::CalibrateCameraRequest>({"images", "pattern"}) +
        ", progress: object = None) -> flexvi._flexvi.CameraCalibration\n\n" +
        R"(Intrinsics and distortion of one camera (as `flexvi calibrate camera`).

From images: calibrate_camera('shots/*.png', 'chessboard:9x7:20', ...).
From arrays: calibrate_camera(object_points=[(N,3) ...], image_points=[(N,2) ...],
image_size=(width, height)) with one array per view (pattern= optional, for the unit).
Options are the command line's, with '-' as '_' (docs/options.md): rational, fix_principal_point,
fix_aspect_ratio, zero_tangential, fix_k3, no_board_warp, outlier_sigmas, opencv_compatible,
uncertainty_distance, std_dev_method ('bootstrap' | 'covariance'), bootstrap_samples, seed;
detection: detector, opencv_corners, min_corners, cache, no_cache, threads.
progress: callable(stage, done, total). Returns a flexvi.CameraCalibration.)";
    m.def(
        "calibrate_camera",
        [](const py::object& images, const py::object& pattern, const py::kwargs& kwargs) {
          const std::set<std::string> own = {"object_points", "image_points", "image_size", "progress", "cache",
                                             "no_cache", "threads"};
          ops::CalibrateCameraRequest request;
          ReadKwargs(kwargs, &request, own);
          ReadHostDetectionOptions(kwargs, &request.detection);
          const auto arg = [&kwargs](const char* name) {
            return kwargs.contains(name) ? py::reinterpret_borrow<py::object>(kwargs[name]) : py::none();
          };
          const py::object object_points = arg("object_points"), image_points = arg("image_points");
          LongCall call(arg("progress"));
          if (images.is_none()) {
            Require(!object_points.is_none() && !image_points.is_none(),
                    "give images and pattern, or object_points, image_points and image_size");
            const auto obj = PointSetsOf<3>(object_points, "object_points");
            const auto img = PointSetsOf<2>(image_points, "image_points");
            Require(obj.size() == img.size(), std::to_string(obj.size()) + " object point sets but " +
                                                  std::to_string(img.size()) + " image point sets");
            std::vector<ViewObservations> views;
            for (size_t i = 0; i < obj.size(); ++i) {
              Require(obj[i].size() == img[i].size(), "view " + std::to_string(i) + ": " +
                                                          std::to_string(obj[i].size()) + " object points but " +
                                                          std::to_string(img[i].size()) + " image points");
              views.push_back({"view " + std::to_string(i), obj[i], img[i]});
            }
            const auto [w, h] = ImageSizeOf(arg("image_size"));
            const Pattern p = ArraysPattern(pattern);
            request.SolverOptions();  // checked before the work
            request.MapOptions();
            auto pf = call.Progress();
            return call.Run([&] { return ops::RunFromViews(request, p, std::move(views), w, h, pf); });
          }
          Require(object_points.is_none() && image_points.is_none(), "give images or point arrays, not both");
          // The images as Python gives them: an image set or a list of paths (checked here).
          const Pattern p = PatternOf(pattern);
          const auto files = ImageFiles(images);
          request.SolverOptions();  // checked before the work
          request.MapOptions();
          auto pf = call.Progress();
          return call.Run([&] { return ops::RunOnFiles(request, p, files, pf); });
        },
        "images"_a = py::none(), "pattern"_a = py::none(), doc.c_str());
  }

  // --- Stereo --------------------------------------------------------------------------
  py::class_<StereoRig>(m, "StereoRig", "Two cameras and their relative pose: x_right = R x_left + T.")
      .def(py::init([](const Camera& l, const Camera& r, const Eigen::Matrix3d& R, const Eigen::Vector3d& T) {
             RequireBaseline(T);
             return StereoRig{l, r, Rigid3::FromMatrix((Eigen::Matrix4d() << R, T, 0, 0, 0, 1).finished())};
           }),
           "left"_a, "right"_a, "R"_a, "T"_a)
      .def_readonly("left", &StereoRig::left)
      .def_readonly("right", &StereoRig::right)
      .def_property_readonly("R", [](const StereoRig& r) { return r.T_right_left.RotationMatrix(); })
      .def_property_readonly("T", [](const StereoRig& r) { return Eigen::Vector3d(r.T_right_left.translation()); })
      .def_property_readonly("T_right_left", [](const StereoRig& r) { return r.T_right_left.Matrix(); });

  py::class_<StereoCalibration>(m, "StereoCalibration", "The result of calibrate_stereo.")
      .def_property_readonly("rig", &StereoCalibration::Rig)
      .def_property_readonly("M1", [](const StereoCalibration& s) { return s.result.left.CameraMatrix(); })
      .def_property_readonly("D1", [](const StereoCalibration& s) { return py::array(py::cast(s.result.left.Distortion())); })
      .def_property_readonly("M2", [](const StereoCalibration& s) { return s.result.right.CameraMatrix(); })
      .def_property_readonly("D2", [](const StereoCalibration& s) { return py::array(py::cast(s.result.right.Distortion())); })
      .def_property_readonly("R", [](const StereoCalibration& s) { return s.result.T_right_left.RotationMatrix(); })
      .def_property_readonly("T", [](const StereoCalibration& s) { return Eigen::Vector3d(s.result.T_right_left.translation()); })
      .def_property_readonly("E", [](const StereoCalibration& s) { return s.result.E; })
      .def_property_readonly("F", [](const StereoCalibration& s) { return s.result.F; })
      .def_property_readonly("baseline", [](const StereoCalibration& s) { return s.result.T_right_left.translation().norm(); })
      .def_property_readonly("rms", [](const StereoCalibration& s) { return s.result.rms_px; })
      .def_property_readonly("pairs_used", [](const StereoCalibration& s) { return s.result.pairs_used; })
      .def_property_readonly("corners_rejected", [](const StereoCalibration& s) { return s.result.corners_rejected; })
      .def_property_readonly("focal_scale", [](const StereoCalibration& s) { return s.result.focal_scale; })
      .def_property_readonly("metric_note", [](const StereoCalibration& s) { return s.result.metric_note; })
      .def_property_readonly("board_warp", [](const StereoCalibration& s) { return s.result.board_warp; })
      .def_property_readonly("pairs", [](const StereoCalibration& s) {
        py::list l;
        for (const auto& p : s.result.pairs)
          l.append(py::dict("left"_a = p.left_file, "right"_a = p.right_file, "used"_a = p.used,
                            "left_rms_px"_a = p.left_rms_px, "right_rms_px"_a = p.right_rms_px,
                            "epipolar_rms_px"_a = p.epipolar_rms_px, "rigid_rms_px"_a = p.rigid_rms_px,
                            "right_renumbered"_a = p.right_renumbered, "reason"_a = p.reason));
        return l;
      })
      .def_property_readonly("std_dev_method", [](const StereoCalibration& s) { return s.result.std_dev_method; })
      .def_property_readonly("std_dev", [](const StereoCalibration& s) {
        const auto& r = s.result;
        const int n = 4 + NumDistortionCoefficients(r.left.model());
        py::object rig = py::str(StdDevStatusName(r.rig_std_dev_status));
        if (r.rig_std_dev_status == StdDevStatus::kEstimated)
          rig = py::dict("rotation_vector_deg"_a = r.rotation_std_deg, "T"_a = r.translation_std, "baseline"_a = r.baseline_std);
        return py::dict("M1_D1"_a = StdDevDict(r.left_std_dev, n), "M2_D2"_a = StdDevDict(r.right_std_dev, n), "rig"_a = rig);
      }, "{'M1_D1': {...}, 'M2_D2': {...}, 'rig': {'rotation_vector_deg', 'T', 'baseline'}}")
      .def_property_readonly("std_dev_covariance", [](const StereoCalibration& s) {
        const auto& r = s.result;
        const int n = 4 + NumDistortionCoefficients(r.left.model());
        py::object rig = py::str(StdDevStatusName(r.rig_std_dev_covariance_status));
        if (r.rig_std_dev_covariance_status == StdDevStatus::kEstimated)
          rig = py::dict("rotation_vector_deg"_a = r.rotation_std_deg_covariance, "T"_a = r.translation_std_covariance,
                         "baseline"_a = r.baseline_std_covariance);
        return py::dict("M1_D1"_a = StdDevDict(r.left_std_dev_covariance, n),
                        "M2_D2"_a = StdDevDict(r.right_std_dev_covariance, n), "rig"_a = rig);
      })
      .def_property_readonly("converged", [](const StereoCalibration& s) { return s.result.converged; })
      .def_property_readonly("warnings", [](const StereoCalibration& s) { return AllWarnings(s); },
                             "every warning, as the command line prints them: each camera's coverage, the calibration's")
      .def_property_readonly("image_size", [](const StereoCalibration& s) { return py::make_tuple(s.result.left.width(), s.result.left.height()); })
      .def_property_readonly("unmatched_images", [](const StereoCalibration& s) { return s.detections.unmatched; })
      .def_property_readonly("target_not_found", [](const StereoCalibration& s) { return s.detections.not_found; })
      .def_property_readonly("rectification", [](const StereoCalibration& s) {
        const auto& r = s.rectification;
        return py::dict("R1"_a = r.R1, "R2"_a = r.R2, "P1"_a = r.P1, "P2"_a = r.P2, "Q"_a = r.Q);
      })
      .def("to_json", [](const StereoCalibration& s) { return FiniteJsonText(StereoCalibrationJson(s)); },
           "The JSON of `calibrate stereo --json` (without the report's drawing data).")
      .def("to_yaml", [](const StereoCalibration& s) { return StereoToOpenCVYaml(s.result, s.rectification, s.pattern); },
           "The stereo YAML that `calibrate stereo -o` writes.");

  {
    // The keywords are ops::CalibrateStereoRequest's and ops::DetectionRequest's (the
    // command line's flags): the signature line is printed from their tables.
    py::options signatures;
    signatures.disable_function_signatures();
    const std::string doc =
        "calibrate_stereo(left: object = None, right: object = None, pattern: object = None, *, pairs: object = None, "
        "object_points: object = None, left_points: object = None, right_points: object = None, image_size: object = "
        "None, left_camera: object = None, right_camera: object = None, " +
        SignatureOf<ops::CalibrateStereoRequest>({"uncertainty_distance"}) + ", " +
        SignatureOf<ops::DetectionRequest>() + ", progress: object = None) -> flexvi._flexvi.StereoCalibration\n\n" +
        R"(Both cameras of a stereo rig and their relative pose (as `flexvi calibrate stereo`).

From images: calibrate_stereo('cam1_*.png', 'cam2_*.png', 'chessboard:9x7:20'), pairs
matched by the number in the file names; or pairs='pairs.txt' / a list of (left, right).
From arrays: object_points, left_points, right_points (one array per pair) and image_size.
Options as the command line's (docs/options.md): fix_intrinsics with left_camera, right_camera
(Camera or file), opencv_compatible, rational, no_metric_scale, repeatable, subsets, subset_size,
seed, std_dev_method, bootstrap_samples; detection: detector, opencv_corners, min_corners, cache,
no_cache, threads. Returns a flexvi.StereoCalibration.)";
    m.def(
        "calibrate_stereo",
        [](const py::object& left, const py::object& right, const py::object& pattern, const py::kwargs& kwargs) {
          const std::set<std::string> own = {"pairs",      "object_points", "left_points", "right_points",
                                             "image_size", "left_camera",   "right_camera", "progress"};
          const auto arg = [&kwargs](const char* name) {
            return kwargs.contains(name) ? py::reinterpret_borrow<py::object>(kwargs[name]) : py::none();
          };
          std::set<std::string> not_stereo = own;
          for (const auto& n : ops::OptionNames<ops::DetectionRequest>()) not_stereo.insert(n);
          not_stereo.insert(kHostDetectionOptions.begin(), kHostDetectionOptions.end());
          ops::CalibrateStereoRequest request;
          ReadKwargs(kwargs, &request, not_stereo);
          std::set<std::string> not_detection = own;
          for (const auto& n : ops::OptionNames<ops::CalibrateStereoRequest>()) not_detection.insert(n);
          const ops::DetectionRequest detection = DetectionOf(kwargs, not_detection);
          StereoCalibrationChoices choices = request.choices;
          choices.threads = detection.threads;
          choices.Check();  // before any work
          // As experiment stereo-repeatability's --subset-size.
          RequireIn("subset_size", choices.subset_size, 3, 100000, "--subset-size of experiment stereo-repeatability");
          const py::object pairs = arg("pairs"), object_points = arg("object_points"),
                           left_points = arg("left_points"), right_points = arg("right_points"),
                           image_size = arg("image_size"), left_camera = arg("left_camera"),
                           right_camera = arg("right_camera");
          StereoCalibration s;
          LongCall call(arg("progress"));
          if (left.is_none() && pairs.is_none()) {
            Require(!object_points.is_none() && !left_points.is_none() && !right_points.is_none(),
                    "give left and right images (or pairs) with pattern, or object_points, left_points, right_points "
                    "and image_size");
            const auto obj = PointSetsOf<3>(object_points, "object_points");
            const auto lp = PointSetsOf<2>(left_points, "left_points");
            const auto rp = PointSetsOf<2>(right_points, "right_points");
            Require(obj.size() == lp.size() && obj.size() == rp.size(), "object_points, left_points and right_points "
                                                                        "must hold one array per pair each");
            for (size_t i = 0; i < obj.size(); ++i) {
              Require(obj[i].size() == lp[i].size() && obj[i].size() == rp[i].size(),
                      "pair " + std::to_string(i) + ": the point arrays differ in length");
              s.detections.pairs.push_back({"left " + std::to_string(i), "right " + std::to_string(i), obj[i], lp[i], rp[i]});
            }
            std::tie(s.detections.width, s.detections.height) = ImageSizeOf(image_size);
            s.pattern = ArraysPattern(pattern);
          } else {
            s.pattern = PatternOf(pattern);
            std::vector<std::pair<std::string, std::string>> files;
            if (!pairs.is_none() && !py::isinstance<py::str>(pairs) && !py::hasattr(pairs, "__fspath__")) {
              if (!py::isinstance<py::iterable>(pairs)) WrongType("pairs", "a pairs list file or a list of (left, right)", pairs);
              for (const py::handle& h : pairs) {
                const std::string name = "pairs[" + std::to_string(files.size()) + "]";
                if (IsPath(h) || !py::isinstance<py::sequence>(h) || py::len(h) != 2)
                  WrongType(name, "a (left, right) pair of paths", h);
                const py::sequence lr = py::reinterpret_borrow<py::sequence>(h);
                files.emplace_back(PathText(lr[0], name + "[0]"), PathText(lr[1], name + "[1]"));
                for (const auto& f : {files.back().first, files.back().second})
                  Require(FileExists(f), "image " + Quote(f) + " does not exist");
              }
              Require(!files.empty(), "the list of pairs is empty");
            } else {
              std::vector<std::string> unmatched;
              files = StereoImagePairs(OptionalPath(left, "left"), OptionalPath(right, "right"),
                                       OptionalPath(pairs, "pairs"), &unmatched);
              s.detections.unmatched = unmatched;
            }
            const DetectorOptions d = detection.ToDetectorOptions();
            auto pf = call.Progress();
            auto unmatched = s.detections.unmatched;
            s.detections = call.Run([&] { return DetectStereoPairs(files, s.pattern, d, pf); });
            s.detections.unmatched = unmatched;
          }
          Require(!choices.fix_intrinsics || (!left_camera.is_none() && !right_camera.is_none()),
                  "fix_intrinsics needs left_camera and right_camera");
          std::optional<FixedStereoCameras> fixed;
          if (choices.fix_intrinsics) {
            fixed = FixedStereoCameras{CameraOf(left_camera, "left_camera"), CameraOf(right_camera, "right_camera"),
                                       IsPath(left_camera) ? PathText(left_camera, "left_camera") : "left_camera",
                                       IsPath(right_camera) ? PathText(right_camera, "right_camera") : "right_camera"};
          }
          auto pf = call.Progress();
          return call.Run([&] { return CalibrateStereoFromDetections(s.pattern, std::move(s.detections), choices, fixed, pf); });
        },
        "left"_a = py::none(), "right"_a = py::none(), "pattern"_a = py::none(), doc.c_str());
  }

  m.def("triangulate",
        [](const py::object& stereo, const py::object& left_points, const py::object& right_points) {
          // Pixel pairs in memory through the command line's operation (ops/triangulate.h).
          ops::TriangulateRequest request;
          request.stereo = IsPath(stereo) ? PathText(stereo, "stereo") : "(a flexvi object)";
          ops::TriangulateInputs in;
          in.rig = RigOf(stereo, &in.unit);
          const auto l = PointsOf<2>(left_points, "left_points");
          const auto r = PointsOf<2>(right_points, "right_points");
          Require(l.size() == r.size(), "left_points and right_points differ in length");
          for (size_t i = 0; i < l.size(); ++i) in.pixels.emplace_back(l[i], r[i]);
          const ops::TriangulateResult t = ops::Run(request, in);
          return py::make_tuple(PointsArray<3>(t.points), py::array(py::cast(t.epipolar_px)));
        },
        "stereo"_a, "left_points"_a, "right_points"_a,
        "Points (N, 3) in the left camera frame (target unit) and each right point's distance to its epipolar "
        "line (N,), px, as `flexvi triangulate` prints them; stereo: a StereoRig, StereoCalibration or stereo YAML "
        "file.");

  // --- Operations (src/flexvi/ops/): keyword arguments are the Request's options ---------
  {
    // The keywords are the Requests' options: each signature line is printed from its table.
    py::options signatures;
    signatures.disable_function_signatures();

    py::class_<ops::CheckStereoResult>(m, "CheckStereoResult", "The result of check_stereo.")
        .def_property_readonly("pairs_checked", [](const ops::CheckStereoResult& r) { return r.check.pairs_checked; })
        .def_property_readonly("pairs_skipped", [](const ops::CheckStereoResult& r) { return r.check.pairs_skipped; },
                               "'file: reason' of each pair left out")
        .def_property_readonly("distances", [](const ops::CheckStereoResult& r) { return r.check.distances; })
        .def_property_readonly("mean_error", [](const ops::CheckStereoResult& r) { return r.check.mean_error; },
                               "the bias: mean of (distance - spacing), target unit")
        .def_property_readonly("std_error", [](const ops::CheckStereoResult& r) { return r.check.std_error; })
        .def_property_readonly("mean_abs_error", [](const ops::CheckStereoResult& r) { return r.check.mean_abs_error; })
        .def_property_readonly("max_abs_error", [](const ops::CheckStereoResult& r) { return r.check.max_abs_error; })
        .def_property_readonly("errors", [](const ops::CheckStereoResult& r) { return py::array(py::cast(r.check.errors)); },
                               "every neighbour distance's error, target unit")
        .def_property_readonly("pairs", [](const ops::CheckStereoResult& r) -> py::object { return JsonToPython(ops::ToJson(r))["pairs"]; },
                               "per pair: left, right, mean_error, ..., cameras_disagree_along_baseline, predicted_bias")
        .def_readonly("nominal", &ops::CheckStereoResult::nominal, "the pattern's spacing")
        .def_readonly("unit", &ops::CheckStereoResult::unit)
        .def("to_json", [](const ops::CheckStereoResult& r) { return FiniteJsonText(ops::ToJson(r)); },
             "The JSON text of `flexvi check stereo --json` (ops/check_stereo_json.h: the one implementation).")
        .def("__getitem__", [](const ops::CheckStereoResult& r, const std::string& key) -> py::object {
               return JsonToPython(ops::ToJson(r))[py::str(key)];
             }, "key"_a, "result['mean_error']: a key of to_json()");

    const std::string check_stereo_doc =
        "check_stereo(stereo: object, left: object = None, right: object = None, pattern: object = None, *, " +
        SignatureOf<ops::CheckStereoRequest>({"stereo", "left", "right", "pattern"}) +
        ", progress: object = None) -> flexvi._flexvi.CheckStereoResult\n\n" +
        R"(Neighbouring target points triangulated against the spacing (as `flexvi check stereo`).

stereo: a StereoRig, StereoCalibration or stereo YAML file (the pattern's unit must be its).
left, right: image sets (glob, folder, list file), paired by the number in the file names,
or pairs='pairs.txt' (one 'left,right' line a pair). pattern: 'chessboard:9x7:20' or a
flexvi.Pattern. Options are the command line's, with '-' as '_' (docs/options.md).
Returns a flexvi.CheckStereoResult: the bias (mean_error), mean_abs_error, every error, per
pair; to_json() is the text of `flexvi check stereo --json`.)";
    m.def("check_stereo",
          [](const py::object& stereo, const py::object& left, const py::object& right, const py::object& pattern,
             const py::kwargs& kwargs) {
            ops::CheckStereoRequest r;
            std::set<std::string> own = {"pairs", "progress"};
            own.insert(kHostDetectionOptions.begin(), kHostDetectionOptions.end());
            ReadKwargs(kwargs, &r, own);
            ReadHostDetectionOptions(kwargs, &r.detection);
            // Paths or objects: read here, the rest as the command line's.
            ops::CheckStereoInputs in;
            in.rig = RigOf(stereo, &in.rig_unit);
            in.pattern = PatternOf(pattern);
            r.stereo = IsPath(stereo) ? PathText(stereo, "stereo") : "(a flexvi object)";
            r.pattern = in.pattern.ToString();
            r.images.left = OptionalPath(left, "left");
            r.images.right = OptionalPath(right, "right");
            r.images.pairs = kwargs.contains("pairs") ? OptionalPath(kwargs["pairs"], "pairs") : "";
            std::vector<std::string> unmatched;
            in.pairs = r.images.Pairs(&unmatched);
            LongCall call(ProgressArgument(kwargs));
            auto pf = call.Progress();
            return call.Run([&] { return ops::Run(r, in, pf); });
          },
          "stereo"_a, "left"_a = py::none(), "right"_a = py::none(), "pattern"_a = py::none(), check_stereo_doc.c_str());

    py::class_<ops::LocateResult>(m, "LocateResult", "The result of locate.")
        .def_property_readonly("T_camera_target",
                               [](const ops::LocateResult& r) { return r.location.T_camera_target.Matrix(); },
                               "4x4, target unit")
        .def_property_readonly("rms_px", [](const ops::LocateResult& r) { return r.location.rms_px; },
                               "reprojection RMS of the pattern's points")
        .def_property_readonly("homography_target_to_undistorted_px",
                               [](const ops::LocateResult& r) { return r.location.homography_target_to_undistorted_px; },
                               "target plane (x, y in the target unit) to undistorted pixels")
        .def_property_readonly("image", [](const ops::LocateResult& r) { return r.location.image; })
        .def_readonly("unit", &ops::LocateResult::unit)
        .def("to_json", [](const ops::LocateResult& r) { return FiniteJsonText(ops::ToJson(r)); },
             "The JSON text of `flexvi locate --json` (ops/locate_json.h: the one implementation).");

    const std::string locate_doc =
        "locate(camera: object, images: object, pattern: object, *, " +
        SignatureOf<ops::LocateRequest>({"camera", "images", "pattern"}) +
        ", progress: object = None) -> flexvi._flexvi.LocateResult\n\n" +
        R"(The pose of a fixed target from one image (as `flexvi locate`).

camera: a flexvi.Camera, CameraCalibration or OpenCV YAML camera file. images: one image (a
path, or a glob, folder, list file or list giving one). pattern: 'chessboard:9x7:20' or a
flexvi.Pattern. Options are the command line's, with '-' as '_' (docs/options.md).
Returns a flexvi.LocateResult: T_camera_target (4x4), rms_px, the homography of the target
plane; to_json() is the text of `flexvi locate --json`.)";
    m.def("locate",
          [](const py::object& camera, const py::object& images, const py::object& pattern, const py::kwargs& kwargs) {
            ops::LocateRequest r;
            std::set<std::string> own = {"progress"};
            own.insert(kHostDetectionOptions.begin(), kHostDetectionOptions.end());
            ReadKwargs(kwargs, &r, own);
            ReadHostDetectionOptions(kwargs, &r.detection);
            ops::LocateInputs in;
            in.camera = CameraOf(camera, "camera");
            in.camera_name = IsPath(camera) ? "camera file " + Quote(PathText(camera, "camera")) : "the camera given";
            in.pattern = PatternOf(pattern);
            in.images = ImageFiles(images);
            r.camera = IsPath(camera) ? PathText(camera, "camera") : "(a flexvi object)";
            r.images = IsPath(images) ? PathText(images, "images") : "(a list)";
            r.pattern = in.pattern.ToString();
            LongCall call(ProgressArgument(kwargs));
            auto pf = call.Progress();
            return call.Run([&] { return ops::Run(r, in, pf); });
          },
          "camera"_a, "images"_a, "pattern"_a, locate_doc.c_str());

    // Rectification and undistortion maps: the command line's alpha (ops/remap_images.h).
    const std::string rectify_doc =
        "rectify(stereo: object, *, " +
        SignatureOf<ops::RectifyRequest>({"stereo", "left", "right", "pairs", "lines", "maps"}) +
        ") -> dict\n\nRectification (R1 R2 P1 P2 Q, cv::stereoRectify's) and the maps (height x width float32, "
        "cv::remap's) of both cameras, as `flexvi rectify --maps` writes them (rectify_maps.yml.gz).";
    m.def("rectify",
          [](const py::object& stereo, const py::kwargs& kwargs) {
            ops::RectifyRequest r;
            ReadKwargs(kwargs, &r);
            r.maps = true;
            r.stereo = IsPath(stereo) ? PathText(stereo, "stereo") : "(a flexvi object)";
            const StereoRig rig = RigOf(stereo);
            RequireMapSize(rig.left);
            ops::RectifyResult out =
                ops::Run(r, rig, IsPath(stereo) ? "stereo file " + Quote(r.stereo) : "the stereo rig", nullptr);
            const auto& q = out.maps.rectification;
            return py::dict("R1"_a = q.R1, "R2"_a = q.R2, "P1"_a = q.P1, "P2"_a = q.P2, "Q"_a = q.Q,
                            "left_map_x"_a = out.maps.left_x, "left_map_y"_a = out.maps.left_y,
                            "right_map_x"_a = out.maps.right_x, "right_map_y"_a = out.maps.right_y);
          },
          "stereo"_a, rectify_doc.c_str());

    const std::string undistort_maps_doc =
        "undistort_maps(camera: object, *, " + SignatureOf<ops::UndistortRequest>({"camera", "images"}) +
        ") -> dict\n\nMaps that remove the camera's distortion (height x width float32, cv::remap's) and the new "
        "camera matrix, as `flexvi undistort` uses them.";
    m.def("undistort_maps",
          [](const py::object& camera_arg, const py::kwargs& kwargs) {
            ops::UndistortRequest r;
            ReadKwargs(kwargs, &r);
            const Camera camera = CameraOf(camera_arg, "camera");
            RequireMapSize(camera);
            UndistortMaps maps = MakeUndistortMaps(camera, r.alpha);
            return py::dict("map_x"_a = maps.map_x, "map_y"_a = maps.map_y, "new_camera_matrix"_a = maps.new_camera_matrix);
          },
          "camera"_a, undistort_maps_doc.c_str());

    const std::string undistort_doc =
        "undistort(camera: object, image: numpy.ndarray, *, " +
        SignatureOf<ops::UndistortRequest>({"camera", "images"}) +
        ") -> numpy.ndarray\n\nThe image with the lens distortion removed (as `flexvi undistort`, the same "
        "pixels); alpha 0 keeps valid pixels only, 1 every source pixel.";
    m.def("undistort",
          [](const py::object& camera_arg, py::array image, const py::kwargs& kwargs) {
            ops::UndistortRequest r;
            ReadKwargs(kwargs, &r);
            const Camera camera = CameraOf(camera_arg, "camera");
            Require(image.ndim() == 2 || (image.ndim() == 3 && image.shape(2) <= 4),
                    "image must be an (H, W) or (H, W, C) array");
            Require(image.shape(0) == camera.height() && image.shape(1) == camera.width(),
                    "the image is not " + std::to_string(camera.width()) + "x" + std::to_string(camera.height()) +
                        " like the camera");
            int depth = 0;
            if (image.dtype().is(py::dtype::of<uint8_t>())) depth = CV_8U;
            else if (image.dtype().is(py::dtype::of<uint16_t>())) depth = CV_16U;
            else if (image.dtype().is(py::dtype::of<float>())) depth = CV_32F;
            else throw Error("image must be uint8, uint16 or float32");
            const int channels = image.ndim() == 3 ? static_cast<int>(image.shape(2)) : 1;
            py::array in = py::array::ensure(image, py::array::c_style);
            const cv::Mat src(camera.height(), camera.width(), CV_MAKETYPE(depth, channels), const_cast<void*>(in.data()));
            UndistortMaps maps = MakeUndistortMaps(camera, r.alpha);
            py::array out(image.dtype(), std::vector<py::ssize_t>(image.shape(), image.shape() + image.ndim()));
            cv::Mat dst(camera.height(), camera.width(), CV_MAKETYPE(depth, channels), out.mutable_data());
            {
              py::gil_scoped_release release;
              ops::RemapImage(maps.map_x, maps.map_y, src, &dst);
            }
            return out;
          },
          "camera"_a, "image"_a, undistort_doc.c_str());
  }

  // --- Hand-eye ------------------------------------------------------------------------
  py::class_<HandEyeCalibration>(m, "HandEyeCalibration", "The result of calibrate_handeye.")
      .def_property_readonly("X", [](const HandEyeCalibration& c) { return c.result.X.Matrix(); },
                             "T_flange_camera (eye-in-hand) or T_base_camera (eye-to-hand), 4x4")
      .def_property_readonly("x_name", [](const HandEyeCalibration& c) { return c.result.x_name; })
      .def_property_readonly("T_flange_camera", [](const HandEyeCalibration& c) -> py::object {
        if (c.options.setup != HandEyeSetup::kEyeInHand) return py::none();
        return py::cast(c.result.X.Matrix());
      }, "4x4 (eye-in-hand; None eye-to-hand)")
      .def_property_readonly("T_base_camera", [](const HandEyeCalibration& c) -> py::object {
        if (c.options.setup != HandEyeSetup::kEyeToHand) return py::none();
        return py::cast(c.result.X.Matrix());
      }, "4x4 (eye-to-hand; None eye-in-hand)")
      .def_property_readonly("unit", [](const HandEyeCalibration& c) { return c.result.unit; })
      .def_property_readonly("method", &HandEyeCalibration::MethodName)
      .def_property_readonly("std_dev", [](const HandEyeCalibration& c) { return HandEyeStdDevDict(c.result.std_dev); },
                             "{'translation', 'rotation_deg', 'method'} (bootstrap over poses), None when not computed")
      .def_property_readonly("std_dev_reason", [](const HandEyeCalibration& c) { return c.result.std_dev.reason; })
      .def_property_readonly("std_dev_covariance", [](const HandEyeCalibration& c) { return HandEyeStdDevDict(c.result.std_dev_covariance); })
      .def_property_readonly("translation_variance", [](const HandEyeCalibration& c) { return c.result.translation_variance; },
                             "per axis, of T_base_target (eye-to-hand T_flange_target) over the poses")
      .def_property_readonly("translation_variance_sum", [](const HandEyeCalibration& c) { return c.result.translation_variance_sum; })
      .def_property_readonly("rotation_spread_deg", [](const HandEyeCalibration& c) { return c.result.rotation_spread_deg; })
      .def_property_readonly("precision_of", [](const HandEyeCalibration& c) { return c.result.fixed_name; })
      .def_property_readonly("fixed_per_pose", [](const HandEyeCalibration& c) { return PosesArray(c.result.fixed_per_pose); },
                             "(N, 4, 4): T_base_target per pose (eye-to-hand T_flange_target)")
      .def_property_readonly("movements", [](const HandEyeCalibration& c) {
        std::vector<std::vector<double>> rows;
        for (const auto& mv : c.result.movements) rows.push_back({double(mv.i), double(mv.j), mv.translation, mv.rotation_deg});
        return TableDict({"i", "j", "translation", "rotation_deg"}, rows);
      }, "each movement pair's misfit under X: columns i, j, translation, rotation_deg")
      .def_property_readonly("near_half_turn_movements", [](const HandEyeCalibration& c) { return c.result.near_half_turn_movements; })
      .def_property_readonly("converged", [](const HandEyeCalibration& c) -> py::object {
        if (!c.result.has_solver) return py::none();
        return py::bool_(c.result.converged);
      }, "the refinement converged (None for closed forms)")
      .def_property_readonly("reprojection_rms_px", [](const HandEyeCalibration& c) -> py::object {
        if (c.reprojection_rms_px < 0) return py::none();
        return py::float_(c.reprojection_rms_px);
      })
      .def_property_readonly("outlier_elimination", [](const HandEyeCalibration& c) -> py::object {
        const auto& e = c.elimination;
        if (!e.done) return py::none();
        return py::dict("threshold"_a = e.threshold, "movements_kept"_a = e.movements, "poses_kept"_a = e.poses,
                        "poses_without_kept_movements"_a = e.poses_without_movements,
                        "var_sum_before"_a = e.var_sum_before, "var_sum_after"_a = c.result.translation_variance_sum);
      })
      .def_property_readonly("warnings", [](const HandEyeCalibration& c) { return HandEyeWarnings(c); })
      .def_property_readonly("notes", [](const HandEyeCalibration& c) {
        std::vector<std::string> n = c.result.notes;
        n.insert(n.end(), c.notes.begin(), c.notes.end());
        return n;
      })
      .def("to_yaml", &HandEyeToYaml, "The YAML that `calibrate handeye -o` writes.")
      .def("to_json", &HandEyeToJson, "The JSON that `calibrate handeye --json` prints.");

  m.def("calibrate_handeye",
        [](const py::object& T_base_flange, const py::object& T_camera_target, const std::string& method,
           const std::string& setup, const std::string& pairs, const std::string& outliers, int bootstrap,
           uint64_t seed, bool allow_degenerate, const std::string& unit, const py::object& poses,
           const py::object& images, const py::object& camera, const py::object& robot_poses,
           const py::object& pattern, const py::object& cache, bool no_cache, int threads, py::object progress) {
          HandEyeCalibrationOptions options;
          HandEyeOptions& o = options.handeye;
          o.method = ParseHandEyeMethod(method);
          Require(pairs == "all" || pairs == "consecutive", "pairs must be all or consecutive, not " + Quote(pairs));
          Require(setup == "eye-in-hand" || setup == "eye-to-hand", "setup must be eye-in-hand or eye-to-hand, not " + Quote(setup));
          Require(outliers == "none" || outliers == "precision", "outliers must be none or precision, not " + Quote(outliers));
          Require(bootstrap >= 0 && bootstrap <= 100000, "bootstrap must be in 0..100000");
          o.pairs = pairs == "all" ? PairMode::kAll : PairMode::kConsecutive;
          o.setup = setup == "eye-in-hand" ? HandEyeSetup::kEyeInHand : HandEyeSetup::kEyeToHand;
          o.allow_degenerate = allow_degenerate;
          o.bootstrap_samples = bootstrap;
          o.seed = seed;
          options.outliers = outliers == "precision" ? HandEyeOutliers::kPrecision : HandEyeOutliers::kNone;
          const int given = !T_base_flange.is_none() + !poses.is_none() + !images.is_none();
          Require(given == 1, "give T_base_flange and T_camera_target arrays, or poses (a pose file), or images with "
                              "camera, robot_poses and pattern");
          LongCall call(progress);
          HandEyeImagePoses from_images;
          PoseSet set;
          if (!images.is_none()) {
            Require(!camera.is_none() && !robot_poses.is_none() && !pattern.is_none(),
                    "images need camera (intrinsics), robot_poses (a file or an (N, 4, 4) array of T_base_flange) and "
                    "pattern");
            const Camera cam = CameraOf(camera, "camera");
            const Pattern p = PatternOf(pattern);
            std::string robot_unit = unit;
            std::vector<Rigid3> robot;
            if (py::isinstance<py::str>(robot_poses) || py::hasattr(robot_poses, "__fspath__")) {
              robot = LoadRobotPoses(PathText(robot_poses, "robot_poses"), &robot_unit);
            } else {
              RequireUnitWord(unit, "unit");
              robot = PosesOf(robot_poses, "robot_poses");
            }
            const auto files = ImageFiles(images);
            const DetectorOptions d = DetectorOf("classic", cache, no_cache, false, threads);
            auto pf = call.Progress();
            const auto det = call.Run([&] { return DetectImages(files, p, d, pf); });
            const std::string camera_file = IsPath(camera) ? PathText(camera, "camera") : "camera";
            from_images = CameraPosesFromImages(cam, p, det, robot, robot_unit, "images", camera_file);
            set = from_images.poses;
          } else if (!poses.is_none()) {
            set = LoadPoseSet(PathText(poses, "poses"));
          } else {
            Require(!T_camera_target.is_none(), "give T_camera_target with T_base_flange");
            set.T_base_flange = PosesOf(T_base_flange, "T_base_flange");
            set.T_camera_target = PosesOf(T_camera_target, "T_camera_target");
            Require(set.T_base_flange.size() == set.T_camera_target.size(),
                    std::to_string(set.T_base_flange.size()) + " robot poses but " +
                        std::to_string(set.T_camera_target.size()) + " camera poses: they must match one to one");
            RequireUnitWord(unit, "unit");
            set.unit = unit;
            set.source = "arrays";
          }
          const HandEyeImagePoses* im = images.is_none() ? nullptr : &from_images;
          return call.Run([&] { return RunHandEyeCalibration(set, options, im); });
        },
        "T_base_flange"_a = py::none(), "T_camera_target"_a = py::none(), py::kw_only(), "method"_a = "refined",
        "setup"_a = "eye-in-hand", "pairs"_a = "all", "outliers"_a = "none", "bootstrap"_a = 200, "seed"_a = 1,
        "allow_degenerate"_a = false, "unit"_a = "mm", "poses"_a = py::none(), "images"_a = py::none(),
        "camera"_a = py::none(), "robot_poses"_a = py::none(), "pattern"_a = py::none(), "cache"_a = py::none(),
        "no_cache"_a = false, "threads"_a = 0, "progress"_a = py::none(),
        R"(The camera-robot transform (as `flexvi calibrate handeye`).

calibrate_handeye(T_base_flange, T_camera_target) with (N, 4, 4) arrays (eye-to-hand:
T_base_flange still the robot's pose), or poses='poses.json', or images='shots/*.png' with
camera=, robot_poses= (file or (N, 4, 4) array) and pattern=. method: refined | park |
tsai | horaud | andreff | daniilidis | shah | li; setup: eye-in-hand | eye-to-hand;
pairs: all | consecutive; outliers: none | precision; bootstrap (resamples, 0: none),
seed, allow_degenerate, unit (of the arrays). Returns a flexvi.HandEyeCalibration with
T_flange_camera (or T_base_camera) and the diagnostics.)");

  // --- Experiments ---------------------------------------------------------------------
  m.def("true_intrinsics",
        [](const py::object& images, const py::object& pattern, int runs, int size, const std::vector<int>& sizes,
           uint64_t seed, bool full_model, const py::object& cache, bool no_cache, int threads, py::object progress) {
          TrueIntrinsicsChoices choices;
          choices.runs = runs;
          choices.size = size;
          choices.sizes = sizes;
          choices.seed = seed;
          choices.full_model = full_model;
          choices.threads = threads;
          choices.Check();  // before any work
          const Pattern p = PatternOf(pattern);
          const auto files = ImageFiles(images);
          const DetectorOptions d = DetectorOf("classic", cache, no_cache, false, threads);
          LongCall call(progress);
          auto pf = call.Progress();
          const auto det = call.Run([&] { return DetectImages(files, p, d, pf); });
          const auto views = ViewsFromDetections(p, det);
          const TrueIntrinsicsExperiment e = call.Run(
              [&] { return RunTrueIntrinsicsExperiment(p, views, det.front().width, det.front().height, choices, pf); });
          const TrueIntrinsicsResult& r = e.result;
          const auto& names = TrueIntrinsicsColumnNames();
          std::vector<std::string> cols(names.begin(), names.end());
          std::vector<std::vector<double>> rows;
          for (const auto& run : r.runs) rows.push_back(std::vector<double>(run.begin(), run.end()));
          py::dict table = TableDict(cols, rows);
          table["kept"] = py::array(py::cast(std::vector<bool>(r.kept.begin(), r.kept.end())));
          py::dict fits;
          for (int c = 0; c < kTrueIntrinsicsColumns; ++c)
            fits[names[c]] = py::dict("mean"_a = r.fits[c].mean, "std"_a = r.fits[c].std,
                                      "std_dev_of_mean"_a = r.fits[c].std_of_mean,
                                      "times_outside_band"_a = r.fits[c].outside);
          // The command line's summary.json, as Python objects.
          py::object summary = py::module_::import("json").attr("loads")(FiniteJsonText(TrueIntrinsicsSummaryJson(e)));
          return py::dict("runs"_a = table, "fits"_a = fits, "camera"_a = r.camera, "runs_kept"_a = r.runs_kept,
                          "runs_dropped"_a = r.runs_dropped, "rejection_rounds"_a = r.rounds,
                          "failures"_a = r.failures, "views"_a = views.size(), "subset_size"_a = size,
                          "std_dev_of_mean_method"_a = r.std_of_mean_method, "model"_a = choices.ModelName(),
                          "all_images"_a = e.all_images.camera,
                          "all_images_default_model"_a =
                              e.default_all ? py::cast(e.default_all->camera) : py::object(py::none()),
                          "summary"_a = summary);
        },
        "images"_a, "pattern"_a, py::kw_only(), "runs"_a = 100, "size"_a = 12, "sizes"_a = std::vector<int>(),
        "seed"_a = 1, "full_model"_a = false,
        "cache"_a = py::none(), "no_cache"_a = false, "threads"_a = 0, "progress"_a = py::none(),
        R"(True intrinsics by distribution fitting over random image subsets (as `flexvi experiment
true-intrinsics`). Returns a dict: runs (a table: one array per column rms fx fy cx cy k1
k2 p1 p2 k3, and kept), fits (per parameter mean, std, std_dev_of_mean), camera (the
fitted means), runs_kept, runs_dropped, failures, model, all_images (the calibration on all
images with the runs' model), all_images_default_model (None with full_model), summary (the
command line's summary.json: also the spread at each of `sizes`, e.g. sizes=[8, 12, 20]).)");

  m.def("handeye_outliers",
        [](const py::object& T_base_flange, const py::object& T_camera_target, const py::object& poses,
           const std::vector<py::object>& evaluate, const std::vector<double>& thresholds, const std::string& setup,
           const std::string& method, uint64_t seed, bool reject_poses, const std::string& unit, py::object progress) {
          // As the command line's --thresholds, before any work: each threshold is a hand-eye solve.
          Require(thresholds.size() <= 1000, "thresholds holds " + std::to_string(thresholds.size()) +
                                                 " values; the limit is 1000 (each one is a hand-eye solve, as the "
                                                 "command line's --thresholds)");
          for (size_t k = 0; k < thresholds.size(); ++k) RequireFinite("thresholds[" + std::to_string(k) + "]", thresholds[k]);
          std::vector<std::string> evaluate_files;
          for (size_t k = 0; k < evaluate.size(); ++k)
            evaluate_files.push_back(PathText(evaluate[k], "evaluate[" + std::to_string(k) + "]"));
          PoseSet set;
          if (!poses.is_none()) {
            set = LoadPoseSet(PathText(poses, "poses"));
          } else {
            Require(!T_base_flange.is_none() && !T_camera_target.is_none(),
                    "give T_base_flange and T_camera_target arrays, or poses (a pose file)");
            set.T_base_flange = PosesOf(T_base_flange, "T_base_flange");
            set.T_camera_target = PosesOf(T_camera_target, "T_camera_target");
            Require(set.T_base_flange.size() == set.T_camera_target.size(), "T_base_flange and T_camera_target differ in length");
            RequireUnitWord(unit, "unit");
            set.unit = unit;
          }
          std::vector<PoseSet> others;
          for (const auto& f : evaluate_files) others.push_back(LoadPoseSet(f));
          Require(setup == "eye-in-hand" || setup == "eye-to-hand", "setup must be eye-in-hand or eye-to-hand");
          HandEyeOutlierOptions o;
          o.handeye.setup = setup == "eye-in-hand" ? HandEyeSetup::kEyeInHand : HandEyeSetup::kEyeToHand;
          o.solver = ParseHandEyeMethod(method);
          Require(IsMovementMethod(o.solver), "method must be a movement solver: park, tsai, horaud, andreff or daniilidis");
          o.seed = seed;
          o.reject_poses = reject_poses;
          o.thresholds = thresholds;
          LongCall call(progress);
          o.progress = call.Progress();
          const HandEyeOutlierResult r = call.Run([&] { return EliminateHandEyeOutliers(set, o, others); });
          std::vector<std::vector<double>> rows;
          for (const auto& row : r.sweep)
            rows.push_back({row.threshold, double(row.movements_kept), double(row.poses_kept), double(row.skipped),
                            row.variance.x(), row.variance.y(), row.variance.z(), row.var_sum, row.var_sum_kept});
          py::list comparison;
          for (const auto& c : r.comparison)
            comparison.append(py::dict("method"_a = c.name, "movements_kept"_a = c.movements_kept,
                                       "var_sum_all_poses"_a = c.var_sum, "var_sum_out_of_sample"_a = c.var_sum_other,
                                       "T_flange_camera"_a = c.X.Matrix()));
          py::dict out("sweep"_a = TableDict({"threshold", "movements_kept", "poses_kept", "skipped", "var_x", "var_y",
                                              "var_z", "var_sum", "var_sum_kept_poses"},
                                             rows),
                       "optimal_threshold"_a = r.optimal_threshold, "var_sum_before"_a = r.var_sum_before,
                       "var_sum_after"_a = r.var_sum_after, "movements_kept"_a = r.kept_movements.size(),
                       "movement_pairs"_a = r.movement_pairs, "kept_movements"_a = r.kept_movements,
                       "movement_misfit"_a = py::dict("translation"_a = py::array(py::cast(r.movement_translation)),
                                                      "rotation_deg"_a = py::array(py::cast(r.movement_rotation_deg))),
                       "poses_without_kept_movements"_a = r.poses_without_movements,
                       "T_flange_camera"_a = r.X_after.Matrix(), "T_flange_camera_before"_a = r.X_before.Matrix(),
                       "comparison"_a = comparison, "unit"_a = set.unit, "notes"_a = r.notes);
          py::list held;
          for (size_t k = 0; k < r.cross_validation.held_out_msd.size(); ++k)
            held.append(py::dict("method"_a = r.cross_validation.held_out_msd[k].first,
                                 "mean_squared_distance"_a = r.cross_validation.held_out_msd[k].second,
                                 "median_squared_distance"_a = r.cross_validation.held_out_median[k].second));
          out["cross_validation"] = py::dict("folds"_a = r.cross_validation.folds,
                                             "held_out_poses"_a = r.cross_validation.held_out_poses, "methods"_a = held);
          if (r.pose_rejection.computed)
            out["pose_rejection"] = py::dict("threshold"_a = r.pose_rejection.threshold,
                                             "rejected_poses"_a = r.pose_rejection.rejected_poses,
                                             "var_sum_kept_poses"_a = r.pose_rejection.var_sum_kept,
                                             "var_sum_all_poses"_a = r.pose_rejection.var_sum_all,
                                             "T_flange_camera"_a = r.pose_rejection.X.Matrix());
          out["summary"] = py::module_::import("json").attr("loads")(
              FiniteJsonText(HandEyeOutliersSummaryJson(r, set.unit, method)));  // the CLI's summary.json
          return out;
        },
        "T_base_flange"_a = py::none(), "T_camera_target"_a = py::none(), py::kw_only(), "poses"_a = py::none(),
        "evaluate"_a = std::vector<py::object>(), "thresholds"_a = std::vector<double>(), "setup"_a = "eye-in-hand",
        "method"_a = "park", "seed"_a = 1, "reject_poses"_a = false, "unit"_a = "mm", "progress"_a = py::none(),
        R"(Hand-eye outlier elimination by precision assessment (as `flexvi experiment
handeye-outliers`): the threshold sweep as a table (sweep: threshold, movements_kept,
poses_kept, skipped, var_x, var_y, var_z, var_sum, var_sum_kept_poses), the optimum,
Var_sum before and after, the alternatives' comparison and the cross-validation.
thresholds: a list (empty: automatic); evaluate: further pose files of the same rig.)");

  m.def("stereo_repeatability",
        [](const py::object& left, const py::object& right, const py::object& pattern, const py::object& pairs,
           int runs, int subsets, int subset_size, uint64_t seed, const py::object& cache, bool no_cache, int threads,
           py::object progress) {
          // The command line's ranges (experiment stereo-repeatability), before any work.
          RequireIn("runs", runs, 2, 100000, "--runs");
          RequireIn("subsets", subsets, 1, 100000, "--subsets");
          RequireIn("subset_size", subset_size, 3, 100000, "--subset-size");
          Require(threads >= 0, "threads must be 0 (all cores) or more");
          const Pattern p = PatternOf(pattern);
          std::vector<std::string> unmatched;
          const auto files = StereoImagePairs(OptionalPath(left, "left"), OptionalPath(right, "right"),
                                              OptionalPath(pairs, "pairs"), &unmatched);
          const DetectorOptions d = DetectorOf("classic", cache, no_cache, false, threads);
          LongCall call(progress);
          auto pf = call.Progress();
          const auto det = call.Run([&] { return DetectStereoPairs(files, p, d, pf); });
          RepeatableStereoOptions o;
          o.num_subsets = subsets;
          o.subset_size = subset_size;
          o.seed = seed;
          o.threads = threads;
          const auto r = call.Run([&] { return StereoRepeatabilityExperiment(det.pairs, det.width, det.height, runs, o); });
          auto table = [](const std::vector<RigSample>& s) {
            py::array_t<double> F({static_cast<py::ssize_t>(s.size()), py::ssize_t{3}, py::ssize_t{3}});
            py::array_t<double> R({static_cast<py::ssize_t>(s.size()), py::ssize_t{3}, py::ssize_t{3}});
            py::array_t<double> T({static_cast<py::ssize_t>(s.size()), py::ssize_t{3}});
            auto f = F.mutable_unchecked<3>();
            auto rr = R.mutable_unchecked<3>();
            auto t = T.mutable_unchecked<2>();
            for (size_t k = 0; k < s.size(); ++k) {
              for (int i = 0; i < 9; ++i) f(k, i / 3, i % 3) = s[k].F[i], rr(k, i / 3, i % 3) = s[k].R[i];
              for (int i = 0; i < 3; ++i) t(k, i) = s[k].T[i];
            }
            return py::dict("F"_a = F, "R"_a = R, "T"_a = T);
          };
          auto arr = [](const auto& a) { return py::array(py::cast(std::vector<double>(a.begin(), a.end()))); };
          return py::dict("repeatable"_a = table(r.repeatable), "plain"_a = table(r.plain),
                          "F_variance"_a = py::dict("repeatable"_a = arr(r.F_variance_repeatable), "plain"_a = arr(r.F_variance_plain)),
                          "R_variance"_a = py::dict("repeatable"_a = arr(r.R_variance_repeatable), "plain"_a = arr(r.R_variance_plain)),
                          "T_variance"_a = py::dict("repeatable"_a = arr(r.T_variance_repeatable), "plain"_a = arr(r.T_variance_plain)),
                          "pairs_available"_a = det.pairs.size(), "unit"_a = p.unit,
                          "summary"_a = py::module_::import("json").attr("loads")(
                              FiniteJsonText(StereoRepeatabilitySummaryJson(r, runs, o, det.pairs.size(), p.unit))));
        },
        "left"_a = py::none(), "right"_a = py::none(), "pattern"_a = py::none(), py::kw_only(), "pairs"_a = py::none(),
        "runs"_a = 10, "subsets"_a = RepeatableStereoOptions().num_subsets,
        "subset_size"_a = RepeatableStereoOptions().subset_size, "seed"_a = 1, "cache"_a = py::none(),
        "no_cache"_a = false, "threads"_a = 0, "progress"_a = py::none(),
        R"(The spread of F (F33 = 1), R and T over repeated repeatability-oriented stereo
calibrations beside plain ones (as `flexvi experiment stereo-repeatability`): per kind the
runs' F, R (runs x 3 x 3) and T (runs x 3), and the element variances.)");

  // --- Synthetic data ------------------------------------------------------------------
  m.def("synth_camera",
        [](const py::object& out, int views, double blur, double noise, uint64_t seed, const py::object& pattern,
           const py::object& camera) {
          // The command line's ranges (synth camera), before any work.
          RequireIn("views", views, 1, 10000, "--views");
          RequireIn("blur", blur, 0, 20, "--blur");
          RequireIn("noise", noise, 0, 100, "--noise");
          const Camera cam = camera.is_none() ? ExampleCamera() : CameraOf(camera, "camera");
          RequireMapSize(cam);
          const Pattern p = pattern.is_none() ? Pattern::Parse("chessboard:9x7:20") : PatternOf(pattern);
          SynthSetOptions o;
          o.num_views = views;
          o.blur_sigma_px = blur;
          o.noise_sigma = noise;
          o.seed = seed;
          const std::string folder = PathText(out, "out");
          OutputSet outputs;
          outputs.AddFolder(folder);
          {
            py::gil_scoped_release release;
            WriteSyntheticCameraSet(&outputs, folder, cam, p, o);
            outputs.Write(folder + "/true_camera.yaml", CameraToOpenCVYaml(cam));
            outputs.Commit();
          }
          return cam;
        },
        "out"_a, py::kw_only(), "views"_a = 24, "blur"_a = 0.7, "noise"_a = 2.0, "seed"_a = 1, "pattern"_a = py::none(),
        "camera"_a = py::none(),
        "Renders a synthetic set (img_000.png ..., ground_truth.json, true_camera.yaml) into the new folder `out` "
        "(as `flexvi synth camera`); returns the true camera.");

  m.def("render_target",
        [](const Eigen::Matrix4d& T_camera_target, const py::object& camera, const py::object& pattern, double blur,
           double noise, uint64_t seed, const py::object& path) -> py::object {
          RequireIn("blur", blur, 0, 20, "--blur of synth camera");
          RequireIn("noise", noise, 0, 100, "--noise of synth camera");
          const Camera cam = camera.is_none() ? ExampleCamera() : CameraOf(camera, "camera");
          RequireMapSize(cam);
          const Pattern p = pattern.is_none() ? Pattern::Parse("chessboard:9x7:20") : PatternOf(pattern);
          const Rigid3 T = Rigid3::FromMatrix(T_camera_target);
          cv::Mat image;
          {
            py::gil_scoped_release release;
            image = TargetRenderer(cam, p).Render(T, blur, noise, seed);
          }
          if (!path.is_none()) {
            std::vector<uchar> png;
            EncodeImage(".png", image, &png);
            WriteText(path, std::string(png.begin(), png.end()));
          }
          py::array_t<uint8_t> out({static_cast<py::ssize_t>(image.rows), static_cast<py::ssize_t>(image.cols)});
          for (int r = 0; r < image.rows; ++r) std::memcpy(out.mutable_data(r, 0), image.ptr(r), image.cols);
          return std::move(out);
        },
        "T_camera_target"_a, py::kw_only(), "camera"_a = py::none(), "pattern"_a = py::none(), "blur"_a = 0.7,
        "noise"_a = 2.0, "seed"_a = 1, "path"_a = py::none(),
        "Renders the target seen from T_camera_target (4x4) through the camera (default the example camera): an 8-bit "
        "(H, W) array, also written as PNG to `path` when given.");

  m.def("project_views",
        [](const py::object& camera, const py::object& pattern, int count, double noise_px, uint64_t seed) {
          // No command line does this; the bounds are synth camera's (10,000 views) and a
          // total that Python's lists hold in well under a gigabyte.
          RequireIn("count", count, 1, 10000, "--views of synth camera");
          RequireIn("noise_px", noise_px, 0, 100);
          const Camera cam = CameraOf(camera, "camera");
          const Pattern p = PatternOf(pattern);
          Require(double(count) * double(p.Points().size()) <= 1e7,
                  "count x the pattern's points is " + Num(double(count) * double(p.Points().size())) +
                      "; the limit is 10,000,000 correspondences");
          const auto views = ProjectedViews(cam, p, count, noise_px, seed);
          py::list obj, img;
          for (const auto& v : views) {
            obj.append(PointsArray<3>(v.object_points));
            img.append(PointsArray<2>(v.image_points));
          }
          return py::make_tuple(obj, img);
        },
        "camera"_a, "pattern"_a, py::kw_only(), "count"_a = 20, "noise_px"_a = 0.1, "seed"_a = 1,
        "Synthetic correspondences without rendering: (object_points, image_points), one (N, 3) and (N, 2) array a "
        "view, the pattern projected through the camera from random poses plus Gaussian pixel noise.");

  m.def("synth_handeye",
        [](int poses, double rotation_noise, double translation_noise, int outliers, uint64_t seed) {
          RequireIn("poses", poses, 3, 100000, "--poses");
          RequireIn("rotation_noise", rotation_noise, 0, 180);
          RequireIn("translation_noise", translation_noise, 0, 1e6);
          RequireIn("outliers", outliers, 0, poses - 1);
          SynthHandEyeOptions o;
          o.num_poses = poses;
          o.rotation_noise_deg = rotation_noise;
          o.translation_noise = translation_noise;
          o.num_outliers = outliers;
          o.seed = seed;
          const SynthHandEyeSet s = MakeSyntheticHandEye(o);
          return py::dict("T_base_flange"_a = PosesArray(s.poses.T_base_flange),
                          "T_camera_target"_a = PosesArray(s.poses.T_camera_target), "unit"_a = s.poses.unit,
                          "T_flange_camera"_a = s.T_flange_camera.Matrix(), "T_base_target"_a = s.T_base_target.Matrix(),
                          "outliers"_a = s.outliers);
        },
        py::kw_only(), "poses"_a = 20, "rotation_noise"_a = SynthHandEyeOptions().rotation_noise_deg,
        "translation_noise"_a = SynthHandEyeOptions().translation_noise, "outliers"_a = 0, "seed"_a = 1,
        "A synthetic hand-eye pose set for a known X (as `flexvi synth handeye`): a dict of (N, 4, 4) arrays and the "
        "truth (T_flange_camera, T_base_target, the planted outliers).");

  // --- Files ---------------------------------------------------------------------------
  m.def("read_camera", [](const py::object& path) { return ReadOpenCVCamera(PathText(path, "path")); }, "path"_a,
        "A camera from an OpenCV YAML/XML camera file (or M1/D1 of a stereo file).");
  m.def("write_camera",
        [](const py::object& path, const py::object& what) {
          if (py::isinstance<CameraCalibration>(what)) {
            const auto& c = what.cast<const CameraCalibration&>();
            WriteText(path, CameraCalibrationToOpenCVYaml(c.run.result, c.run.pattern));
          } else {
            if (!py::isinstance<Camera>(what)) WrongType("camera", "flexvi.Camera or flexvi.CameraCalibration", what);
            WriteText(path, CameraToOpenCVYaml(what.cast<Camera>()));
          }
        },
        "path"_a, "camera"_a, "Writes a CameraCalibration (with its std devs) or a Camera as OpenCV YAML.");
  m.def("write_ros_camera_info",
        [](const py::object& path, const py::object& camera, const std::string& name) {
          if (!py::isinstance<CameraCalibration>(camera) && !py::isinstance<Camera>(camera))
            WrongType("camera", "flexvi.Camera or flexvi.CameraCalibration", camera);
          const Camera c = CameraOf(camera, "camera");
          RequireRosName(name);
          WriteText(path, CameraToRosCameraInfoYaml(c, name));
        },
        "path"_a, "camera"_a, py::kw_only(), "camera_name"_a = "camera", "A ROS camera_info YAML (as --ros).");
  m.def("read_stereo",
        [](const py::object& path) {
          std::string unit;
          const StereoRig rig = ReadStereoRig(PathText(path, "path"), &unit);
          return py::make_tuple(rig, unit);
        },
        "path"_a, "(StereoRig, unit) from a stereo YAML (M1 D1 M2 D2 R T).");
  m.def("write_stereo",
        [](const py::object& path, const StereoCalibration& s) { WriteText(path, StereoToOpenCVYaml(s.result, s.rectification, s.pattern)); },
        "path"_a, "stereo"_a, "Writes a StereoCalibration as the stereo YAML of `calibrate stereo -o`.");
  m.def("write_ros_stereo_camera_info",
        [](const py::object& path, const StereoCalibration& s, bool left, const std::string& name) {
          RequireRosName(name);
          WriteText(path, StereoToRosCameraInfoYaml(s.Rig(), s.rectification, s.pattern.unit, left, name));
        },
        "path"_a, "stereo"_a, py::kw_only(), "left"_a = true, "camera_name"_a = "left",
        "One camera's ROS camera_info YAML of a rig (as --ros-left / --ros-right).");
  m.def("read_poses",
        [](const py::object& path) {
          const PoseSet s = LoadPoseSet(PathText(path, "path"));
          return py::dict("T_base_flange"_a = PosesArray(s.T_base_flange), "T_camera_target"_a = PosesArray(s.T_camera_target),
                          "unit"_a = s.unit);
        },
        "path"_a, "A hand-eye pose file (JSON or CSV, docs): T_base_flange, T_camera_target as (N, 4, 4), unit.");
  m.def("write_poses",
        [](const py::object& path, const py::object& T_base_flange, const py::object& T_camera_target,
           const std::string& unit) {
          PoseSet s;
          s.T_base_flange = PosesOf(T_base_flange, "T_base_flange");
          s.T_camera_target = PosesOf(T_camera_target, "T_camera_target");
          Require(s.T_base_flange.size() == s.T_camera_target.size(), "T_base_flange and T_camera_target differ in length");
          RequireUnitWord(unit, "unit");
          s.unit = unit;
          WriteText(path, PoseSetToJson(s));
        },
        "path"_a, "T_base_flange"_a, "T_camera_target"_a, py::kw_only(), "unit"_a = "mm",
        "Writes a pose file in the 2014 JSON form (T_base_flange, T_object_camera).");
  m.def("read_robot_poses",
        [](const py::object& path) {
          std::string unit;
          const auto poses = LoadRobotPoses(PathText(path, "path"), &unit);
          return py::make_tuple(PosesArray(poses), unit);
        },
        "path"_a, "(T_base_flange (N, 4, 4), unit) from a robot pose JSON.");
  m.def("read_handeye",
        [](const py::object& path) {
          const HandEyeFile f = ReadHandEyeYaml(PathText(path, "path"));
          return py::dict("X"_a = f.X.Matrix(), "x_name"_a = f.x_name, "unit"_a = f.unit, "method"_a = f.method,
                          "setup"_a = f.setup);
        },
        "path"_a, "A hand-eye YAML (calibrate handeye -o): X under its name, unit, method, setup.");
  m.def("write_handeye", [](const py::object& path, const HandEyeCalibration& c) { WriteText(path, HandEyeToYaml(c)); },
        "path"_a, "calibration"_a, "Writes the YAML of `calibrate handeye -o`.");
  m.def("read_detections",
        [](const py::object& path) {
          Pattern p;
          auto d = DetectionsFromJson(ReadFile(PathText(path, "path"), kDetectionsFile), &p);
          return py::make_tuple(p, d);
        },
        "path"_a, "(Pattern, [Detection]) from a detections JSON (flexvi detect -o).");
  m.def("write_detections",
        [](const py::object& path, const py::object& pattern, const std::vector<Detection>& detections) {
          WriteText(path, DetectionsToJson(PatternOf(pattern), detections));
        },
        "path"_a, "pattern"_a, "detections"_a, "Writes detections as `flexvi detect -o` does.");
  m.def("read_point_pairs",
        [](const py::object& path) {
          const std::string p = PathText(path, "path");
          const auto pairs = ParsePointPairsCsv(ReadFile(p, kPointFile), p);
          std::vector<Eigen::Vector2d> l, r;
          for (const auto& [a, b] : pairs) l.push_back(a), r.push_back(b);
          return py::make_tuple(PointsArray<2>(l), PointsArray<2>(r));
        },
        "path"_a, "(left (N, 2), right (N, 2)) pixels from a triangulation CSV (xl,yl,xr,yr a line).");
  m.def("write_point_pairs",
        [](const py::object& path, const py::object& left, const py::object& right) {
          const auto l = PointsOf<2>(left, "left"), r = PointsOf<2>(right, "right");
          Require(l.size() == r.size(), "left and right differ in length");
          // As the reader (io/point_csv.h): pixels of 1e7 or more are refused.
          for (size_t i = 0; i < l.size(); ++i)
            Require(l[i].cwiseAbs().maxCoeff() < 1e7 && r[i].cwiseAbs().maxCoeff() < 1e7,
                    "point pair " + std::to_string(i) + " has a coordinate of 1e7 pixels or more");
          std::string text = "xl,yl,xr,yr\n";
          char buf[128];
          for (size_t i = 0; i < l.size(); ++i) {
            std::snprintf(buf, sizeof(buf), "%.10g,%.10g,%.10g,%.10g\n", l[i].x(), l[i].y(), r[i].x(), r[i].y());
            text += buf;
          }
          WriteText(path, text);
        },
        "path"_a, "left"_a, "right"_a, "Writes a triangulation CSV (xl,yl,xr,yr a line).");
  m.def("default_cache_dir", &DefaultCacheDir, "The detection cache folder (~/.cache/flexvi).");
}
