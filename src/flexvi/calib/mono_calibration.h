// Single-camera calibration from views of a planar target: OpenCV's model and
// objective (sum of squared pixel reprojection errors), solved with Ceres on the
// problem's sparse structure (each view's pose touches only itself and the shared
// intrinsics; the poses are eliminated by the Schur complement). Initialised the
// standard way: Zhang's homography-based closed form (cv::initCameraMatrix2D), then a
// PnP pose per view. Optionally beyond OpenCV, as mrcal does: a two-parameter bow of the
// target and iterated k-sigma rejection of individual corner outliers.
//
//   Z. Zhang, "A flexible new technique for camera calibration", IEEE TPAMI 22(11), 2000.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "flexvi/camera/camera.h"
#include "flexvi/geometry/rigid3.h"
#include "flexvi/target/detect.h"

namespace flexvi {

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
  double function_tolerance = 1e-12; // stop when the cost changes by less (relative)
  // Solver threads. 1 is fastest here: each view is small, and thread hand-offs cost
  // more than they save (docs/benchmarks.md); 0: all cores.
  int threads = 1;
  bool compute_std_dev = true;       // standard deviations from the covariance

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

struct MonoCalibrationResult {
  Camera camera;
  double rms_px = 0;         // sqrt(mean squared pixel distance), OpenCV's definition
  // Standard deviations of the intrinsic parameters (layout of camera.h; 0 when held
  // fixed), from the covariance at the optimum scaled by the residual variance.
  std::array<double, kNumIntrinsics> std_dev{};
  bool board_warp_estimated = false;
  Eigen::Vector2d board_warp = Eigen::Vector2d::Zero();      // target unit
  Eigen::Vector2d board_warp_std = Eigen::Vector2d::Zero();
  std::vector<ViewReport> views;
  std::vector<RejectedPoint> rejected_points;
  int points_used = 0;
  int iterations = 0;        // summed over the solves
  int solves = 0;
};

// Throws flexvi::Error when there are too few views or points for the model.
MonoCalibrationResult CalibrateCamera(const std::vector<ViewObservations>& views, int image_width,
                                      int image_height, const MonoCalibrationOptions& options);

// Indices (camera.h layout) of the intrinsics the options hold constant.
std::vector<int> ConstantIntrinsicIndices(const MonoCalibrationOptions& options);

// Names of the intrinsic parameters in camera.h's layout: fx fy cx cy k1 .. k6.
const std::array<const char*, kNumIntrinsics>& IntrinsicNames();

}  // namespace flexvi
