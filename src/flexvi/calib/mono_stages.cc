#include "flexvi/calib/mono_stages.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/calib3d.hpp>

#include "flexvi/calib/corner_outliers.h"
#include "flexvi/calib/mono_solvers.h"
#include "flexvi/calib/target_pose.h"
#include "flexvi/core/error.h"

namespace flexvi::mono_stages {

BoardExtent CheckViews(const std::vector<ViewObservations>& views, int width, int height) {
  Require(width > 0 && height > 0, "image size is unknown or zero");
  Require(views.size() >= 3, "only " + std::to_string(views.size()) +
                                 " views with the target found; calibration needs at least 3 "
                                 "(take more images showing the whole target)");
  for (const auto& v : views) {
    Require(v.object_points.size() == v.image_points.size() && v.object_points.size() >= 4,
            "view '" + v.file + "' has fewer than 4 points or mismatched point lists");
    for (const auto& p : v.image_points)
      Require(p.allFinite(), "view '" + v.file + "' has a NaN or infinite image point");
  }
  BoardExtent extent = BoardExtent::Empty();
  for (const auto& v : views)
    for (const auto& p : v.object_points) {
      Require(std::abs(p.z()) < 1e-9, "target points must be planar (z = 0)");
      extent.Include(p);
    }
  Require(extent.Spans(), "target points are collinear: check the pattern");
  return extent;
}

SolverState ClosedFormStart(const std::vector<ViewObservations>& views, int width, int height,
                            const MonoCalibrationOptions& o) {
  // Zhang's closed form for the camera matrix, then one PnP pose per view.
  std::vector<std::vector<cv::Point3f>> obj(views.size());
  std::vector<std::vector<cv::Point2f>> img(views.size());
  for (size_t v = 0; v < views.size(); ++v) {
    for (size_t i = 0; i < views[v].object_points.size(); ++i) {
      const auto& p = views[v].object_points[i];
      obj[v].emplace_back(p.x(), p.y(), 0.f);
      img[v].emplace_back(views[v].image_points[i].x(), views[v].image_points[i].y());
    }
  }
  cv::Mat k0 = cv::initCameraMatrix2D(obj, img, cv::Size(width, height),
                                      o.fix_aspect_ratio ? o.aspect_ratio : 0.0);
  SolverState s;
  s.intrinsics.fill(0.0);
  s.intrinsics[0] = k0.at<double>(0, 0);
  s.intrinsics[1] = k0.at<double>(1, 1);
  s.intrinsics[2] = k0.at<double>(0, 2);
  s.intrinsics[3] = k0.at<double>(1, 2);
  if (o.fix_aspect_ratio) s.intrinsics[0] = o.aspect_ratio * s.intrinsics[1];
  Require(std::isfinite(s.intrinsics[0]) && s.intrinsics[0] > 0 && s.intrinsics[1] > 0,
          "cannot initialise the focal length: the views are degenerate (all fronto-parallel "
          "or all alike); tilt the target between images");
  s.poses.resize(views.size());
  s.active.resize(views.size());
  // IPPE alone: the closed-form planar pose is start enough for the solve that follows.
  const Camera start(width, height, o.model, s.intrinsics);
  for (size_t v = 0; v < views.size(); ++v) {
    s.poses[v] = ToRotationVectorTranslation(
        SolveTargetPose(start, views[v].object_points, views[v].image_points, TargetPoseRefinement::kNone));
    s.active[v].assign(views[v].object_points.size(), 1);
  }
  return s;
}

SolverState StartFromCamera(const Camera& start, const std::vector<ViewObservations>& views) {
  SolverState s;
  s.intrinsics = start.params();
  // OpenCV's 5-parameter model has no k4..k6: held at 0, as the closed form starts them.
  if (start.model() == DistortionModel::kOpenCV5) s.intrinsics[9] = s.intrinsics[10] = s.intrinsics[11] = 0;
  s.poses.resize(views.size());
  s.active.resize(views.size());
  for (size_t v = 0; v < views.size(); ++v) {
    s.poses[v] = ToRotationVectorTranslation(
        SolveTargetPose(start, views[v].object_points, views[v].image_points, TargetPoseRefinement::kNone));
    s.active[v].assign(views[v].object_points.size(), 1);
  }
  return s;
}

namespace {

// One solve from *s, by the solver the options name (MonoSolverKind).
mono_solvers::SolveOutcome Solve(const std::vector<ViewObservations>& views, const MonoCalibrationOptions& o,
                                 const BoardExtent& extent, SolverState* s) {
  if (o.solver == MonoSolverKind::kCeres) return mono_solvers::SolveWithCeres(views, o, extent, s);
  const auto costs = mono_solvers::ViewCosts(views, *s, o, extent);
  return mono_solvers::SolveOnNormalEquations(costs, mono_solvers::SharedColumnsOf(o), nullptr, {}, o, s);
}

}  // namespace

std::vector<std::vector<Eigen::Vector2d>> SolveAndRejectCorners(const std::vector<ViewObservations>& views,
                                                                const MonoCalibrationOptions& o,
                                                                const BoardExtent& extent, SolverState* s,
                                                                MonoCalibrationResult* result) {
  std::vector<std::vector<Eigen::Vector2d>> residuals;
  MonoCalibrationOptions resolve = o;  // after a rejection: from the previous optimum
  resolve.initial_trust_region_radius = o.resolve_trust_region_radius;
  for (int round = 0;; ++round) {
    const mono_solvers::SolveOutcome outcome = Solve(views, round == 0 ? o : resolve, extent, s);
    result->iterations += outcome.iterations;
    result->converged = outcome.converged;  // the last solve's is the result's
    result->solver_message = outcome.message;
    ++result->solves;
    residuals = mono_solvers::AllResiduals(views, *s, o, extent);
    if (o.outlier_sigmas <= 0 || round >= o.max_outlier_rounds) break;
    std::vector<std::vector<double>> norms(views.size());
    std::vector<std::vector<char>*> active;
    for (size_t v = 0; v < views.size(); ++v) {
      for (const auto& r : residuals[v]) norms[v].push_back(r.norm());
      active.push_back(&s->active[v]);
    }
    const auto rejected = RejectCornerOutliers(norms, active, {o.outlier_sigmas, o.outlier_floor_px, 6});
    for (const auto& c : rejected) result->rejected_points.push_back({c.group, c.point, c.residual_px});
    if (rejected.empty()) break;
  }
  return residuals;
}

double ReportViews(const std::vector<ViewObservations>& views, const SolverState& s,
                   const std::vector<std::vector<Eigen::Vector2d>>& residuals, MonoCalibrationResult* result) {
  double total_sq = 0;
  int total_points = 0;
  for (size_t v = 0; v < views.size(); ++v) {
    ViewReport report;
    report.file = views[v].file;
    double sq = 0;
    for (size_t i = 0; i < residuals[v].size(); ++i) {
      if (!s.active[v][i]) { ++report.points_rejected; continue; }
      sq += residuals[v][i].squaredNorm();
      ++report.points_used;
    }
    report.rms_px = std::sqrt(sq / std::max(1, report.points_used));
    const auto& p = s.poses[v];
    report.T_camera_target = Rigid3::FromAxisAngle(Eigen::Vector3d(p[0], p[1], p[2]),
                                                   Eigen::Vector3d(p[3], p[4], p[5]));
    total_sq += sq;
    total_points += report.points_used;
    result->views.push_back(report);
  }
  result->rms_px = std::sqrt(total_sq / total_points);
  result->points_used = total_points;
  return total_sq;
}

void FlagViews(double factor, std::vector<ViewReport>* views) {
  std::vector<double> view_rms;
  for (const auto& r : *views) view_rms.push_back(r.rms_px);
  std::nth_element(view_rms.begin(), view_rms.begin() + view_rms.size() / 2, view_rms.end());
  const double median = view_rms[view_rms.size() / 2];
  for (auto& r : *views) {
    if (r.rms_px > factor * median) {
      r.flagged = true;
      char buf[160];
      std::snprintf(buf, sizeof(buf), "RMS %.3f px is %.1fx the median view's %.3f px", r.rms_px,
                    r.rms_px / median, median);
      r.flag_reason = buf;
    }
  }
}

}  // namespace flexvi::mono_stages
