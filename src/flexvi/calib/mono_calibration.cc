#include "flexvi/calib/mono_calibration.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <opencv2/calib3d.hpp>

#include "flexvi/calib/reprojection_cost.h"
#include "flexvi/core/error.h"
#include "flexvi/core/parallel.h"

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
  Require(function_tolerance > 0 && function_tolerance < 1e-3, "function tolerance must be in (0, 1e-3)");
  Require(flag_view_factor > 1, "view flag factor must be above 1");
}

std::vector<ViewObservations> ViewsFromDetections(
    const Pattern& pattern, const std::vector<Detection>& detections,
    std::vector<std::pair<std::string, std::string>>* skipped) {
  std::vector<ViewObservations> views;
  const auto points = pattern.Points();
  for (const auto& d : detections) {
    if (!d.found) {
      if (skipped) skipped->emplace_back(d.file, d.reason);
      continue;
    }
    views.push_back({d.file, points, d.points});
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

namespace {

struct SolverState {
  std::array<double, kNumIntrinsics> intrinsics{};
  std::vector<std::array<double, 6>> poses;
  std::array<double, 2> warp{0, 0};
  std::vector<std::vector<char>> active;  // per view, per point
};

std::unique_ptr<ceres::CostFunction> MakeViewCost(const ViewObservations& v,
                                                  const std::vector<char>& active, bool warp,
                                                  const BoardExtent& extent, double aspect) {
  std::vector<Eigen::Vector3d> obj;
  std::vector<Eigen::Vector2d> img;
  for (size_t i = 0; i < v.object_points.size(); ++i)
    if (active[i]) {
      obj.push_back(v.object_points[i]);
      img.push_back(v.image_points[i]);
    }
  return std::unique_ptr<ceres::CostFunction>(
      ViewReprojectionCost::Create(std::move(obj), std::move(img), warp, extent, aspect));
}

int Solve(const std::vector<ViewObservations>& views, const MonoCalibrationOptions& o,
          const BoardExtent& extent, SolverState* s) {
  ceres::Problem::Options po;
  ceres::Problem problem(po);
  const double aspect = o.fix_aspect_ratio ? o.aspect_ratio : 0.0;
  problem.AddParameterBlock(s->intrinsics.data(), kNumIntrinsics);
  const std::vector<int> constant = ConstantIntrinsicIndices(o);
  if (!constant.empty())
    problem.SetManifold(s->intrinsics.data(), new ceres::SubsetManifold(kNumIntrinsics, constant));
  auto* ordering = new ceres::ParameterBlockOrdering;
  for (size_t v = 0; v < views.size(); ++v) {
    auto cost = MakeViewCost(views[v], s->active[v], o.estimate_board_warp, extent, aspect);
    std::vector<double*> blocks = {s->intrinsics.data(), s->poses[v].data()};
    if (o.estimate_board_warp) blocks.push_back(s->warp.data());
    problem.AddResidualBlock(cost.release(), nullptr, blocks);
    ordering->AddElementToGroup(s->poses[v].data(), 0);
  }
  ordering->AddElementToGroup(s->intrinsics.data(), 1);
  if (o.estimate_board_warp) ordering->AddElementToGroup(s->warp.data(), 1);

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.linear_solver_ordering.reset(ordering);
  so.num_threads = o.threads > 0 ? o.threads : DefaultThreadCount();
  so.max_num_iterations = o.max_iterations;
  so.function_tolerance = o.function_tolerance;
  so.gradient_tolerance = 1e-2 * o.function_tolerance;
  so.parameter_tolerance = o.function_tolerance;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  Require(summary.IsSolutionUsable(),
          "the calibration solver failed (" + summary.message +
              "): check the pattern size and that the images show the target");
  return static_cast<int>(summary.iterations.size());
}

// Residual vectors (pixels) per view, per point, for every point (active or not).
std::vector<std::vector<Eigen::Vector2d>> AllResiduals(const std::vector<ViewObservations>& views,
                                                       const SolverState& s,
                                                       const MonoCalibrationOptions& o,
                                                       const BoardExtent& extent) {
  std::vector<std::vector<Eigen::Vector2d>> out(views.size());
  const double aspect = o.fix_aspect_ratio ? o.aspect_ratio : 0.0;
  for (size_t v = 0; v < views.size(); ++v) {
    const std::vector<char> all(views[v].object_points.size(), 1);
    auto cost = MakeViewCost(views[v], all, o.estimate_board_warp, extent, aspect);
    std::vector<double> r(cost->num_residuals());
    const double* params[3] = {s.intrinsics.data(), s.poses[v].data(), s.warp.data()};
    cost->Evaluate(params, r.data(), nullptr);
    for (size_t i = 0; i < r.size() / 2; ++i) out[v].emplace_back(r[2 * i], r[2 * i + 1]);
  }
  return out;
}

// Standard deviations from the Schur complement of J^T J on the shared parameters.
void ComputeStdDev(const std::vector<ViewObservations>& views, const SolverState& s,
                   const MonoCalibrationOptions& o, const BoardExtent& extent, double sum_sq,
                   int num_residuals, MonoCalibrationResult* result) {
  std::vector<int> free_idx;
  const std::vector<int> constant = ConstantIntrinsicIndices(o);
  for (int i = 0; i < kNumIntrinsics; ++i)
    if (std::find(constant.begin(), constant.end(), i) == constant.end()) free_idx.push_back(i);
  const int nf = static_cast<int>(free_idx.size());
  const int nw = o.estimate_board_warp ? 2 : 0;
  const int ns = nf + nw;
  Eigen::MatrixXd schur = Eigen::MatrixXd::Zero(ns, ns);
  const double aspect = o.fix_aspect_ratio ? o.aspect_ratio : 0.0;
  for (size_t v = 0; v < views.size(); ++v) {
    auto cost = MakeViewCost(views[v], s.active[v], o.estimate_board_warp, extent, aspect);
    const int m = cost->num_residuals();
    std::vector<double> r(m), ji(m * kNumIntrinsics), jp(m * 6), jw(m * 2);
    const double* params[3] = {s.intrinsics.data(), s.poses[v].data(), s.warp.data()};
    double* jac[3] = {ji.data(), jp.data(), jw.data()};
    cost->Evaluate(params, r.data(), jac);
    Eigen::MatrixXd js(m, ns);
    for (int row = 0; row < m; ++row) {
      for (int c = 0; c < nf; ++c) js(row, c) = ji[row * kNumIntrinsics + free_idx[c]];
      for (int c = 0; c < nw; ++c) js(row, nf + c) = jw[row * 2 + c];
    }
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>> jpose(jp.data(), m, 6);
    const Eigen::Matrix<double, 6, 6> vv = jpose.transpose() * jpose;
    const Eigen::MatrixXd w = js.transpose() * jpose;
    schur += js.transpose() * js - w * vv.ldlt().solve(w.transpose());
  }
  const int num_params = ns + 6 * static_cast<int>(views.size());
  const double sigma2 = sum_sq / std::max(1, num_residuals - num_params);
  const Eigen::MatrixXd cov = sigma2 * schur.inverse();
  result->std_dev.fill(0.0);
  for (int c = 0; c < nf; ++c) result->std_dev[free_idx[c]] = std::sqrt(std::max(0.0, cov(c, c)));
  if (o.fix_aspect_ratio) result->std_dev[0] = o.aspect_ratio * result->std_dev[1];
  for (int c = 0; c < nw; ++c) result->board_warp_std[c] = std::sqrt(std::max(0.0, cov(nf + c, nf + c)));
}

}  // namespace

MonoCalibrationResult CalibrateCamera(const std::vector<ViewObservations>& views, int width,
                                      int height, const MonoCalibrationOptions& o) {
  o.Check();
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

  // Zhang's closed form for the camera matrix, then one PnP pose per view.
  std::vector<std::vector<cv::Point3f>> obj(views.size());
  std::vector<std::vector<cv::Point2f>> img(views.size());
  BoardExtent extent{1e300, -1e300, 1e300, -1e300};
  for (size_t v = 0; v < views.size(); ++v) {
    for (size_t i = 0; i < views[v].object_points.size(); ++i) {
      const auto& p = views[v].object_points[i];
      Require(std::abs(p.z()) < 1e-9, "target points must be planar (z = 0)");
      obj[v].emplace_back(p.x(), p.y(), 0.f);
      img[v].emplace_back(views[v].image_points[i].x(), views[v].image_points[i].y());
      extent.x_min = std::min(extent.x_min, p.x());
      extent.x_max = std::max(extent.x_max, p.x());
      extent.y_min = std::min(extent.y_min, p.y());
      extent.y_max = std::max(extent.y_max, p.y());
    }
  }
  Require(extent.x_max > extent.x_min && extent.y_max > extent.y_min,
          "target points are collinear: check the pattern");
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
  for (size_t v = 0; v < views.size(); ++v) {
    cv::Vec3d rvec, tvec;
    // IPPE: the closed-form planar pose, much cheaper than the iterative default.
    cv::solvePnP(obj[v], img[v], k0, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_IPPE);
    s.poses[v] = {rvec[0], rvec[1], rvec[2], tvec[0], tvec[1], tvec[2]};
    s.active[v].assign(views[v].object_points.size(), 1);
  }

  MonoCalibrationResult result;
  std::vector<std::vector<Eigen::Vector2d>> residuals;
  for (int round = 0;; ++round) {
    result.iterations += Solve(views, o, extent, &s);
    ++result.solves;
    residuals = AllResiduals(views, s, o, extent);
    if (o.outlier_sigmas <= 0 || round >= o.max_outlier_rounds) break;
    // k-sigma on the residuals of the points still used: sigma per coordinate.
    double sum_sq = 0;
    int count = 0;
    for (size_t v = 0; v < views.size(); ++v)
      for (size_t i = 0; i < residuals[v].size(); ++i)
        if (s.active[v][i]) { sum_sq += residuals[v][i].squaredNorm(); ++count; }
    const double sigma = std::sqrt(sum_sq / (2.0 * count));
    const double limit = std::max(o.outlier_floor_px, o.outlier_sigmas * sigma);
    int rejected = 0;
    for (size_t v = 0; v < views.size(); ++v) {
      int active_count = static_cast<int>(std::count(s.active[v].begin(), s.active[v].end(), 1));
      for (size_t i = 0; i < residuals[v].size(); ++i) {
        const double e = residuals[v][i].norm();
        if (s.active[v][i] && e > limit && active_count > 6) {
          s.active[v][i] = 0;
          --active_count;
          ++rejected;
          result.rejected_points.push_back({static_cast<int>(v), static_cast<int>(i), e});
        }
      }
    }
    if (rejected == 0) break;
  }

  result.camera = Camera(width, height, o.model, s.intrinsics);
  if (o.fix_aspect_ratio) result.camera.mutable_params()[0] = o.aspect_ratio * s.intrinsics[1];
  result.board_warp_estimated = o.estimate_board_warp;
  result.board_warp = Eigen::Vector2d(s.warp[0], s.warp[1]);
  double total_sq = 0;
  int total_points = 0;
  std::vector<double> view_rms;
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
    view_rms.push_back(report.rms_px);
    result.views.push_back(report);
  }
  result.rms_px = std::sqrt(total_sq / total_points);
  result.points_used = total_points;
  std::nth_element(view_rms.begin(), view_rms.begin() + view_rms.size() / 2, view_rms.end());
  const double median = view_rms[view_rms.size() / 2];
  for (auto& r : result.views) {
    if (r.rms_px > o.flag_view_factor * median) {
      r.flagged = true;
      char buf[160];
      std::snprintf(buf, sizeof(buf), "RMS %.3f px is %.1fx the median view's %.3f px", r.rms_px,
                    r.rms_px / median, median);
      r.flag_reason = buf;
    }
  }
  if (o.compute_std_dev)
    ComputeStdDev(views, s, o, extent, total_sq, 2 * total_points, &result);
  return result;
}

}  // namespace flexvi
