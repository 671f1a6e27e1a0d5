// Single-camera calibration from views of a planar target: OpenCV's model and
// objective (sum of squared pixel reprojection errors), solved by Levenberg-Marquardt on
// the problem's sparse structure (each view's pose touches only itself and the shared
// intrinsics; the poses are eliminated by the Schur complement): by default on the reduced
// normal equations directly, or by Ceres' DENSE_SCHUR (MonoSolverKind). Initialised the
// standard way: Zhang's homography-based closed form (cv::initCameraMatrix2D), then a
// PnP pose per view. Optionally beyond OpenCV, as mrcal does: a two-parameter bow of the
// target and iterated k-sigma rejection of individual corner outliers.
//
//   Z. Zhang, "A flexible new technique for camera calibration", IEEE TPAMI 22(11), 2000.
//
// The standard deviations' settings and types, shared with the stereo solver, are in
// calib/std_dev.h.
#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "flexvi/calib/std_dev.h"
#include "flexvi/camera/camera.h"
#include "flexvi/geometry/rigid3.h"
#include "flexvi/target/detect.h"

namespace flexvi {

// How a camera calibration's solves run (from the closed form, and after each round of
// corner rejection). Both minimise the same objective to the same tolerances.
enum class MonoSolverKind {
  // Levenberg-Marquardt on the reduced normal equations (the poses eliminated view by view,
  // Ceres' damping rule), as the bootstrap resamples: 2-4x fewer instructions than Ceres on
  // these problems (docs/benchmarks.md). The default.
  kNormalEquations,
  // Ceres' DENSE_SCHUR Levenberg-Marquardt: the reference.
  kCeres,
};

struct MonoCalibrationOptions {
  DistortionModel model = DistortionModel::kOpenCV5;  // kRational8 adds k4..k6
  bool fix_principal_point = false;  // keep cx, cy at the initial image centre
  bool fix_aspect_ratio = false;     // keep fx / fy = aspect_ratio
  double aspect_ratio = 1.0;         // fx / fy when fix_aspect_ratio
  bool zero_tangential = false;      // p1 = p2 = 0
  bool fix_k3 = false;               // k3 = 0
  bool fix_focal_length = false;     // keep fx, fy at the initial camera's (CALIB_FIX_FOCAL_LENGTH)
  // Beyond OpenCV (both off with OpenCVCompatible()):
  bool estimate_board_warp = true;   // two-parameter bow of the target, refined jointly
  double outlier_sigmas = 4.0;       // reject corners beyond this many sigmas; 0: never
  double outlier_floor_px = 0.05;    // never reject a corner closer than this (pixels)
  int max_outlier_rounds = 10;       // rejection/re-solve rounds at most
  // Diagnostics: a view is flagged when its RMS exceeds this multiple of the median's.
  double flag_view_factor = 3.0;
  int max_iterations = 100;          // Levenberg-Marquardt iterations a solve
  MonoSolverKind solver = MonoSolverKind::kNormalEquations;
  // Ceres' initial trust region radius (its default) for the solves from the closed form;
  // bootstrap resamples take std_dev_options.resample_trust_region_radius.
  double initial_trust_region_radius = 1e4;
  // The radius of the solves after corners were rejected, which start at the previous
  // optimum: 1e4 damped their first 5 or 6 steps to a crawl (11-13 iterations a round on
  // the real views, 6-8 now, to the same optimum and the same corners).
  double resolve_trust_region_radius = 1e8;
  double function_tolerance = 1e-12; // stop when the cost changes by less (relative)
  // Ceres' other two stopping rules, used by MonoSolverKind::kCeres only (the default solver
  // stops on the function tolerance, or when its model predicts a smaller relative decrease):
  double gradient_tolerance = 1e-14; // stop when max |gradient| is below this (relative)
  double parameter_tolerance = 1e-12;// stop when the step is below this fraction of |x|
  // Solver threads. 1 is fastest here: each view is small, and thread hand-offs cost
  // more than they save (docs/benchmarks.md); 0: all cores.
  int threads = 1;
  bool compute_std_dev = true;       // standard deviations (std_dev_options says how)
  StdDevOptions std_dev_options;
  // Polled at every solver iteration and bootstrap resample (from worker threads); when
  // it returns true the calibration stops and throws flexvi::Error("interrupted"). Empty:
  // never (a service's cancel uses it).
  std::function<bool()> interrupted;

  // The settings under which results are comparable to cv::calibrateCamera's.
  static MonoCalibrationOptions OpenCVCompatible();
  void Check() const;
};

// One image's correspondences: target points (target frame) and where they were seen.
struct ViewObservations {
  std::string file;
  std::vector<Eigen::Vector3d> object_points;
  std::vector<Eigen::Vector2d> image_points;
};

// The found detections as views; `skipped` receives (file, reason) for the others.
std::vector<ViewObservations> ViewsFromDetections(
    const Pattern& pattern, const std::vector<Detection>& detections,
    std::vector<std::pair<std::string, std::string>>* skipped = nullptr);

struct ViewReport {
  std::string file;
  double rms_px = 0;         // over this view's points still used
  int points_used = 0;
  int points_rejected = 0;
  bool flagged = false;      // error far above the rest (see flag_reason)
  std::string flag_reason;
  Rigid3 T_camera_target;
};

struct RejectedPoint {
  int view = 0;              // index into the views given
  int point = 0;             // index into the view's points
  double residual_px = 0;    // its error when rejected
};

// One bootstrap resample that solved: how many times each view was drawn, and the
// resample's camera parameters (camera.h layout, fx tied to fy as the options tie it) and
// board poses (one a view, meaningful where drawn). The projection uncertainty maps
// (calib/projection_uncertainty.h) carry them through the boards to the pixels.
struct BootstrapResample {
  std::vector<int> view_counts;
  std::array<double, kNumIntrinsics> intrinsics{};
  std::vector<Rigid3> T_camera_target;
  int iterations = 0;         // solver steps
  bool handed_over = false;   // a chord step failed: Levenberg-Marquardt finished it
};

struct MonoCalibrationResult {
  Camera camera;
  double rms_px = 0;         // sqrt(mean squared pixel distance), OpenCV's definition
  // Standard deviations of the intrinsic parameters (layout of camera.h): `std_dev` is the
  // figure the tool stands behind, computed by `std_dev_method`; `std_dev_covariance` the
  // covariance's (independent corner noise). A value means something only where its
  // status is kEstimated (it is 0 otherwise, and outputs write the status instead).
  std::array<double, kNumIntrinsics> std_dev{};
  std::array<StdDevStatus, kNumIntrinsics> std_dev_status{};
  std::array<double, kNumIntrinsics> std_dev_covariance{};
  std::array<StdDevStatus, kNumIntrinsics> std_dev_covariance_status{};
  std::string std_dev_method;  // e.g. "bootstrap over views (100 resamples, seed 1)"
  // Covariance of the intrinsics (camera.h layout, kNumIntrinsics square) by std_dev_method:
  // the resamples' sample covariance, or sigma^2 (J^T J)^-1 of the free intrinsics. Zero
  // rows and columns for parameters held fixed; empty when not computed. The reports
  // propagate it to the projection's uncertainty over the image.
  Eigen::MatrixXd intrinsics_covariance;
  // The resamples behind a bootstrap std_dev (empty for the covariance method).
  std::vector<BootstrapResample> bootstrap_resamples;
  // The same figures as IntrinsicsStdDev, the form the solvers (and the stereo result) use;
  // the arrays above stay for the callers that index them.
  IntrinsicsStdDev StdDev() const { return {std_dev, std_dev_status}; }
  IntrinsicsStdDev StdDevCovariance() const { return {std_dev_covariance, std_dev_covariance_status}; }
  void SetStdDev(const IntrinsicsStdDev& sd) {
    std_dev = sd.value;
    std_dev_status = sd.status;
  }
  void SetStdDevCovariance(const IntrinsicsStdDev& sd) {
    std_dev_covariance = sd.value;
    std_dev_covariance_status = sd.status;
  }
  bool board_warp_estimated = false;
  Eigen::Vector2d board_warp = Eigen::Vector2d::Zero();      // target unit
  Eigen::Vector2d board_warp_std = Eigen::Vector2d::Zero();  // by std_dev_method
  Eigen::Vector2d board_warp_std_covariance = Eigen::Vector2d::Zero();
  // Whether the final solve met its tolerances (false: stopped at max_iterations or the
  // like; solver_message says why).
  bool converged = true;
  std::string solver_message;
  // What a user must know about these figures: an over-parameterised model, std devs
  // whose methods disagree, non-convergence. The library prints nothing; the CLI does.
  std::vector<std::string> warnings;
  std::vector<ViewReport> views;
  std::vector<RejectedPoint> rejected_points;
  int points_used = 0;
  int iterations = 0;        // summed over the solves
  int solves = 0;
};

// Throws flexvi::Error when there are too few views or points for the model.
MonoCalibrationResult CalibrateCamera(const std::vector<ViewObservations>& views, int image_width,
                                      int image_height, const MonoCalibrationOptions& options);

// The same calibration from `start`'s intrinsics instead of Zhang's closed form: it reaches
// the same optimum where the closed form does, in fewer iterations from a nearby camera
// (the true-intrinsics experiment starts its subsets at the whole set's calibration;
// MonoCalibrationTest.StartingCameraReachesTheClosedFormsOptimum). `start` has the options'
// model and the images' size; the options hold no parameter fixed (their fixed values come
// from the closed form).
MonoCalibrationResult CalibrateCameraFrom(const Camera& start, const std::vector<ViewObservations>& views,
                                          const MonoCalibrationOptions& o);

// Indices (camera.h layout) of the intrinsics the options hold constant.
std::vector<int> ConstantIntrinsicIndices(const MonoCalibrationOptions& options);
// The others, ascending: the intrinsics a solve estimates.
std::vector<int> FreeIntrinsicIndices(const MonoCalibrationOptions& options);

// Names of the intrinsic parameters in camera.h's layout: fx fy cx cy k1 .. k6.
const std::array<const char*, kNumIntrinsics>& IntrinsicNames();

// The options a bootstrap resample is solved with: the resample tolerance, one thread, a
// wide initial trust region (it starts at the full data's optimum).
MonoCalibrationOptions ResampleOptions(const MonoCalibrationOptions& o);

}  // namespace flexvi
