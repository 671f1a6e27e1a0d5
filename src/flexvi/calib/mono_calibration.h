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
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "flexvi/camera/camera.h"
#include "flexvi/core/bootstrap.h"
#include "flexvi/core/progress.h"
#include "flexvi/geometry/rigid3.h"
#include "flexvi/target/detect.h"

namespace flexvi {

// How the standard deviations a result stands behind (`std_dev`) are computed
// (docs/uncertainty.md).
enum class StdDevMethod {
  // Whole views resampled with replacement and re-solved (seeded, deterministic): captures
  // the errors that are common to a view (board pose, lighting, bow, timing), which on
  // real images dominate. The default.
  kBootstrap,
  // sigma^2 (J^T J)^-1 alone: assumes independent corner noise, and on real images is 2-5x
  // too small.
  kCovariance,
};
const char* StdDevMethodName(StdDevMethod method);

// Whether a parameter has a standard deviation, or why not.
enum class StdDevStatus {
  kNotComputed,   // not asked for, or the method failed (see the result's warnings)
  kEstimated,     // the value is the standard deviation
  kFixed,         // held fixed by the options: no uncertainty is claimed
  kUndetermined,  // the data do not determine it (singular information)
};
const char* StdDevStatusName(StdDevStatus status);

// How a camera's bootstrap resamples are solved (both from the full data's optimum, to the
// resample tolerance, on the same objective).
enum class ResampleSolverKind {
  // Chord (simplified Gauss-Newton) steps on the reduced normal equations the covariance
  // uses (the poses eliminated view by view): the optimum's normal equations for every
  // step, the exact gradient at each, so the same optimum (std devs equal to 1.5e-6 of
  // Gauss-Newton's solved to 1e-13 on the real views); Levenberg-Marquardt takes over if a
  // step fails. A step costs one Jacobian: 3x fewer instructions than Gauss-Newton's, about
  // 10x fewer than Ceres'. The default.
  kGaussNewton,
  // Ceres, as the main solve (resample_trust_region_radius applies): the reference.
  kCeres,
};

// Settings of the standard deviations, shared by the camera and stereo solvers.
struct StdDevOptions {
  bool compute = true;
  StdDevMethod method = StdDevMethod::kBootstrap;
  int bootstrap_samples = 100;        // resamples; the std dev itself is good to ~7% at 100
  uint64_t seed = 1;                  // resampling seed: same seed, same figures
  int threads = 0;                    // resamples solved in parallel; 0: all cores
  double disagreement_factor = 2.0;   // warn when bootstrap and covariance differ by more
  // Resamples start at the optimum and stop at this relative cost change: their scatter,
  // not their last digits, is the figure. 1e-8 (1e-9 before 2026-12-15, 12% more work in
  // calibrate camera): std devs within 1e-3 (relative) of resamples solved to 1e-14
  // (MonoCalibrationTest.BootstrapResamplesReachTheirOptimum, 30 synthetic views; 2.3e-4
  // on the 95 real views), against the bootstrap's own ~7% at 100 resamples.
  double resample_function_tolerance = 1e-8;
  // A camera resample's initial trust region radius when Ceres solves it (kCeres below), or
  // Levenberg-Marquardt finishes it (a chord step failed: kGaussNewton). It
  // starts at the full data's optimum, so a wide region (as the stereo solves have it) takes
  // near Gauss-Newton steps from the first iteration: 4 to 6 iterations a resample on the
  // real views, where Ceres' default 1e4 (the setting before 2026-12-15) took 9 to 11 to
  // the same tolerance and figures (MonoCalibrationTest.BootstrapResamplesReachTheirOptimum).
  double resample_trust_region_radius = 1e8;
  // How a camera's resamples are solved (the stereo resamples are Ceres').
  ResampleSolverKind resample_solver = ResampleSolverKind::kGaussNewton;
  // A parameter is reported as over-parameterised when its variance is this many times what
  // it would be were the other parameters known (variance inflation factor): the data
  // determine only a combination of it with others.
  double max_variance_inflation = 1e5;
  // Called as bootstrap resamples complete: ("bootstrap", done, total), from worker
  // threads; may be empty. An exception it throws stops the calibration and reaches the caller.
  ProgressFn progress;
  void Check() const;
};

// Standard deviations of one camera's intrinsics (camera.h layout); a value means something
// only where its status is kEstimated.
struct IntrinsicsStdDev {
  std::array<double, kNumIntrinsics> value{};
  std::array<StdDevStatus, kNumIntrinsics> status{};
};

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
  IntrinsicsStdDev StdDev() const { return {std_dev, std_dev_status}; }
  IntrinsicsStdDev StdDevCovariance() const { return {std_dev_covariance, std_dev_covariance_status}; }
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

// Names of the intrinsic parameters in camera.h's layout: fx fy cx cy k1 .. k6.
const std::array<const char*, kNumIntrinsics>& IntrinsicNames();

// --- Pieces of the uncertainty shared with the stereo solver (docs/uncertainty.md) ---

// Standard deviations from the information matrix `information` (J^T J of the shared
// parameters, the per-view poses eliminated) times the residual variance `sigma2`, with
// the parameters the data do not determine: a (numerically) singular direction makes its
// parameters kUndetermined; a variance inflation above `max_variance_inflation` names the
// parameter in `over_parameterised` (its std dev stays, large).
struct InformationStdDev {
  std::vector<double> std_dev;
  std::vector<StdDevStatus> status;
  Eigen::MatrixXd covariance;                  // zero when singular
  std::vector<std::string> undetermined;       // names
  std::vector<std::string> over_parameterised; // names, with the partner they trade off with
};
InformationStdDev StdDevFromInformation(const Eigen::MatrixXd& information, double sigma2,
                                        const std::vector<std::string>& names,
                                        double max_variance_inflation);

// The options a bootstrap resample is solved with: the resample tolerance, one thread, a
// wide initial trust region (it starts at the full data's optimum).
MonoCalibrationOptions ResampleOptions(const MonoCalibrationOptions& o);
// The bootstrap driver's settings (core/bootstrap.h) of these std dev options: at least
// min(n, 3) distinct views or pairs a resample.
BootstrapSettings BootstrapSettingsOf(const StdDevOptions& options, int n);
// The warning when the two methods disagree by more than `factor` on any estimated
// parameter (empty when they agree).
std::string DisagreementWarning(const std::vector<std::string>& names, const std::vector<double>& method_sd,
                                const std::vector<double>& covariance_sd, const std::vector<bool>& compare,
                                double factor);

}  // namespace flexvi
