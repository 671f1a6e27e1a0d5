// CalibrateCamera and its options: the checks, the views from detections, which
// intrinsics the options hold, and the order of the stages (mono_stages.h), which live in
// their own files: the start and the views' reports in mono_stages.cc, the solvers in
// mono_normal_equations.cc, mono_chord_solver.cc and mono_ceres_solver.cc (mono_solvers.h),
// the standard deviations in mono_std_dev.cc.
#include "flexvi/calib/mono_calibration.h"

#include <algorithm>
#include <cmath>

#include "flexvi/calib/mono_stages.h"
#include "flexvi/core/error.h"

namespace flexvi {

const std::array<const char*, kNumIntrinsics>& IntrinsicNames() {
  static const std::array<const char*, kNumIntrinsics> names = {
      "fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"};
  return names;
}

MonoCalibrationOptions MonoCalibrationOptions::OpenCVCompatible() {
  MonoCalibrationOptions o;
  o.estimate_board_warp = false;
  o.outlier_sigmas = 0;
  return o;
}

void MonoCalibrationOptions::Check() const {
  Require(!fix_aspect_ratio || aspect_ratio > 0, "aspect ratio must be positive");
  Require(outlier_sigmas == 0 || outlier_sigmas >= 2,
          "outlier threshold must be 0 (off) or at least 2 sigmas");
  Require(max_iterations > 0 && max_outlier_rounds >= 0, "iteration limits must be positive");
  Require(initial_trust_region_radius > 0 && initial_trust_region_radius <= 1e16 &&
              resolve_trust_region_radius > 0 && resolve_trust_region_radius <= 1e16,
          "the initial trust region radii must be in (0, 1e16]");
  Require(function_tolerance > 0 && function_tolerance < 1e-3 && gradient_tolerance > 0 &&
              gradient_tolerance < 1e-3 && parameter_tolerance > 0 && parameter_tolerance < 1e-3,
          "solver tolerances must be in (0, 1e-3)");
  std_dev_options.Check();
  Require(flag_view_factor > 1, "view flag factor must be above 1");
}

std::vector<ViewObservations> ViewsFromDetections(
    const Pattern& pattern, const std::vector<Detection>& detections,
    std::vector<std::pair<std::string, std::string>>* skipped) {
  std::vector<ViewObservations> views;
  for (const auto& d : detections) {
    if (!d.found) {
      if (skipped) skipped->emplace_back(d.file, d.reason);
      continue;
    }
    views.push_back({d.file, DetectedObjectPoints(pattern, d), d.points});  // by id: views may be partial
  }
  return views;
}

std::vector<int> ConstantIntrinsicIndices(const MonoCalibrationOptions& o) {
  std::vector<int> c;
  if (o.fix_aspect_ratio || o.fix_focal_length) c.push_back(0);
  if (o.fix_focal_length) c.push_back(1);
  if (o.fix_principal_point) { c.push_back(2); c.push_back(3); }
  if (o.zero_tangential) { c.push_back(6); c.push_back(7); }
  if (o.fix_k3) c.push_back(8);
  if (o.model == DistortionModel::kOpenCV5) { c.push_back(9); c.push_back(10); c.push_back(11); }
  std::sort(c.begin(), c.end());
  c.erase(std::unique(c.begin(), c.end()), c.end());
  return c;
}

std::vector<int> FreeIntrinsicIndices(const MonoCalibrationOptions& o) {
  std::vector<int> free_idx;
  const std::vector<int> constant = ConstantIntrinsicIndices(o);
  for (int i = 0; i < kNumIntrinsics; ++i)
    if (std::find(constant.begin(), constant.end(), i) == constant.end()) free_idx.push_back(i);
  return free_idx;
}

MonoCalibrationOptions ResampleOptions(const MonoCalibrationOptions& o) {
  MonoCalibrationOptions r = o;
  r.function_tolerance = std::max(o.function_tolerance, o.std_dev_options.resample_function_tolerance);
  r.gradient_tolerance = std::max(o.gradient_tolerance, 1e-2 * r.function_tolerance);
  r.parameter_tolerance = std::max(o.parameter_tolerance, r.function_tolerance);
  r.threads = 1;  // the resamples run in parallel
  r.initial_trust_region_radius = o.std_dev_options.resample_trust_region_radius;
  return r;
}

namespace {

using mono_stages::SolverState;

// The stages after the start: solve and reject corners, report, flag, std devs.
MonoCalibrationResult CalibrateFromState(const std::vector<ViewObservations>& views, int width, int height,
                                         const MonoCalibrationOptions& o, const BoardExtent& extent,
                                         SolverState s) {
  MonoCalibrationResult result;
  const auto residuals = mono_stages::SolveAndRejectCorners(views, o, extent, &s, &result);
  result.camera = Camera(width, height, o.model, s.intrinsics);
  if (o.fix_aspect_ratio) result.camera.mutable_params()[0] = o.aspect_ratio * s.intrinsics[1];
  result.board_warp_estimated = o.estimate_board_warp;
  result.board_warp = Eigen::Vector2d(s.warp[0], s.warp[1]);
  const double total_sq = mono_stages::ReportViews(views, s, residuals, &result);
  mono_stages::FlagViews(o.flag_view_factor, &result.views);
  if (!result.converged)
    result.warnings.push_back("the solver did not converge (" + result.solver_message +
                              "): the result may be off its optimum; raise max_iterations or check the views");
  if (o.compute_std_dev)
    mono_stages::StandardDeviations(views, s, o, extent, total_sq, 2 * result.points_used, &result);
  return result;
}

}  // namespace

MonoCalibrationResult CalibrateCamera(const std::vector<ViewObservations>& views, int width,
                                      int height, const MonoCalibrationOptions& o) {
  o.Check();
  const BoardExtent extent = mono_stages::CheckViews(views, width, height);
  return CalibrateFromState(views, width, height, o, extent, mono_stages::ClosedFormStart(views, width, height, o));
}

MonoCalibrationResult CalibrateCameraFrom(const Camera& start, const std::vector<ViewObservations>& views,
                                          const MonoCalibrationOptions& o) {
  o.Check();
  Require(start.model() == o.model, "the starting camera's distortion model is not the options' model");
  MonoCalibrationOptions nothing_fixed;
  nothing_fixed.model = o.model;
  Require(ConstantIntrinsicIndices(o) == ConstantIntrinsicIndices(nothing_fixed),
          "a calibration from a starting camera holds no parameter fixed: use CalibrateCamera");
  for (double p : start.params()) Require(std::isfinite(p), "the starting camera has a NaN or infinite parameter");
  const BoardExtent extent = mono_stages::CheckViews(views, start.width(), start.height());
  return CalibrateFromState(views, start.width(), start.height(), o, extent, mono_stages::StartFromCamera(start, views));
}

}  // namespace flexvi
