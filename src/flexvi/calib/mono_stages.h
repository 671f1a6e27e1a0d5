#pragma once
// The stages of CalibrateCamera, each a function that a test can call alone. CalibrateCamera
// (mono_calibration.cc) runs them in this order: CheckViews, ClosedFormStart,
// SolveAndRejectCorners, ReportViews, FlagViews, then StandardDeviations. Internal.
#include <array>
#include <vector>

#include "flexvi/calib/board_extent.h"
#include "flexvi/calib/mono_calibration.h"

namespace flexvi::mono_stages {

// What the solver refines: the intrinsics (camera.h layout), each view's pose (rotation
// vector, then translation: T_camera_target), the board's bow, and which of each view's
// points take part (1) or were rejected (0).
struct SolverState {
  std::array<double, kNumIntrinsics> intrinsics{};
  std::vector<std::array<double, 6>> poses;
  std::array<double, 2> warp{0, 0};
  std::vector<std::vector<char>> active;  // per view, per point
};

// The checks of CalibrateCamera's input, each a one-line flexvi::Error, in this order: the
// image size, at least 3 views, each view's point lists (at least 4 points, as many image
// as target points, finite image points), the target points planar (z = 0), not collinear.
// Returns the target points' extent (the board bow's frame).
BoardExtent CheckViews(const std::vector<ViewObservations>& views, int width, int height);

// The start of the solve: Zhang's closed form for fx fy cx cy (cv::initCameraMatrix2D; fx
// = aspect_ratio fy when fix_aspect_ratio), no distortion, no bow, then each view's pose by
// IPPE alone (SolveTargetPose without refinement), every point active. Throws a one-line
// flexvi::Error where the focal length cannot be initialised (degenerate views).
SolverState ClosedFormStart(const std::vector<ViewObservations>& views, int width, int height,
                            const MonoCalibrationOptions& o);

// The start from a known camera instead of the closed form (CalibrateCameraFrom): its
// intrinsics, no bow, each view's pose by IPPE through it (distortion included), every point
// active.
SolverState StartFromCamera(const Camera& start, const std::vector<ViewObservations>& views);

// The solve from `s`, then rounds of corner rejection (RejectCornerOutliers: beyond
// outlier_sigmas sigmas and outlier_floor_px, at least 6 corners kept a view) each followed
// by a solve, until a round rejects nothing or max_outlier_rounds rounds have run (none with
// outlier_sigmas 0). Adds to result's iterations, solves and rejected_points; converged and
// solver_message are the last solve's. Returns the residuals (pixels) of every point, used
// or not, at the final state.
std::vector<std::vector<Eigen::Vector2d>> SolveAndRejectCorners(const std::vector<ViewObservations>& views,
                                                                const MonoCalibrationOptions& o,
                                                                const BoardExtent& extent, SolverState* s,
                                                                MonoCalibrationResult* result);

// Each view's report (its RMS over the points used, the counts used and rejected, its pose)
// appended to result->views, and the RMS and count over all points used. Returns the sum of
// their squared errors (pixels^2).
double ReportViews(const std::vector<ViewObservations>& views, const SolverState& s,
                   const std::vector<std::vector<Eigen::Vector2d>>& residuals, MonoCalibrationResult* result);

// Flags each view whose RMS is above `factor` times the median view's (the upper median for
// an even count), with the reason "RMS X px is Fx the median view's M px".
void FlagViews(double factor, std::vector<ViewReport>* views);

// Both standard deviations of the final state `s` (mono_std_dev.cc): the covariance's, over
// `num_residuals` residuals whose squares sum to `sum_sq`, and (with the bootstrap method)
// the bootstrap's over views, each resample re-solved from `s` with the corners kept as they
// are. Fills result's std dev fields, intrinsics_covariance, board_warp_std*,
// bootstrap_resamples, std_dev_method and the warnings on them.
void StandardDeviations(const std::vector<ViewObservations>& views, const SolverState& s,
                        const MonoCalibrationOptions& o, const BoardExtent& extent, double sum_sq,
                        int num_residuals, MonoCalibrationResult* result);

}  // namespace flexvi::mono_stages
