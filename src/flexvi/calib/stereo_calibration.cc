#include "flexvi/calib/stereo_calibration.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <tuple>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "flexvi/calib/corner_outliers.h"
#include "flexvi/calib/reprojection_cost.h"
#include "flexvi/calib/std_dev_assembly.h"
#include "flexvi/calib/stereo_geometry.h"
#include "flexvi/calib/stereo_stages.h"
#include "flexvi/calib/target_pose.h"
#include "flexvi/core/error.h"
#include "flexvi/core/parallel.h"

namespace flexvi {

void StereoCalibrationOptions::Check() const {
  mono.Check();
  Require(min_gate_px > 0 && gate_factor > 1, "epipolar gate must be positive");
  Require(std::isfinite(max_gate_view_factor) && max_gate_view_factor > 1,
          "max_gate_view_factor must be above 1");
  Require(std::isfinite(misfit_warning_factor) && misfit_warning_factor > 1,
          "misfit_warning_factor must be above 1");
  Require(metric_scale_step > 0 && metric_tolerance > 0 && metric_max_scale > 0 && metric_max_scale < 0.5,
          "metric focal scale settings must be positive (and the maximum below 0.5)");
  Require(metric_cv_folds == 0 || (metric_cv_folds >= 2 && metric_min_pairs_per_fold >= 1),
          "metric depth cross-validation needs 0 (off) or at least 2 folds of at least 1 pair");
  Require(selection_function_tolerance > 0 && selection_gradient_tolerance > 0 && selection_parameter_tolerance > 0,
          "pair selection tolerances must be positive");
}

StereoCalibrationOptions StereoCalibrationOptions::OpenCVCompatible() {
  StereoCalibrationOptions o;
  o.mono = MonoCalibrationOptions::OpenCVCompatible();
  o.reject_inconsistent_pairs = false;
  o.metric_focal_scale = false;
  return o;
}

Eigen::Matrix3d EssentialMatrix(const Rigid3& T_right_left) {
  return Skew(T_right_left.translation()) * T_right_left.RotationMatrix();
}

Eigen::Matrix3d FundamentalMatrix(const Camera& left, const Camera& right, const Rigid3& T_right_left) {
  Eigen::Matrix3d f = right.CameraMatrix().inverse().transpose() * EssentialMatrix(T_right_left) *
                      left.CameraMatrix().inverse();
  return f / f(2, 2);
}

double EpipolarRms(const Camera& left, const Camera& right, const Rigid3& T_right_left,
                   const std::vector<Eigen::Vector2d>& lp, const std::vector<Eigen::Vector2d>& rp) {
  const Eigen::Matrix3d e = EssentialMatrix(T_right_left);
  const double f = 0.5 * (right.fx() + right.fy());
  double sq = 0;
  for (size_t i = 0; i < lp.size(); ++i) {
    const Eigen::Vector2d l = left.Unproject(lp[i]), r = right.Unproject(rp[i]);
    const Eigen::Vector3d line = e * Eigen::Vector3d(l.x(), l.y(), 1);
    const double d = Eigen::Vector3d(r.x(), r.y(), 1).dot(line) / line.head<2>().norm();
    sq += d * d * f * f;
  }
  return std::sqrt(sq / std::max<size_t>(1, lp.size()));
}

namespace {

// The right camera's reprojection of one view, one residual block (2 per point): the
// pose and rig rotations are built once per view rather than once per point.
struct RightViewError {
  RightViewError(std::vector<Eigen::Vector3d> p, std::vector<Eigen::Vector2d> u,
                 std::vector<Eigen::Vector2d> basis, double aspect)
      : p_(std::move(p)), u_(std::move(u)), basis_(std::move(basis)), aspect_(aspect) {}
  template <typename T>
  bool operator()(const T* intrinsics, const T* pose, const T* rig, const T* warp, T* residual) const {
    T rp[9], rr[9];
    ceres::AngleAxisToRotationMatrix(pose, ceres::ColumnMajorAdapter3x3(rp));
    ceres::AngleAxisToRotationMatrix(rig, ceres::ColumnMajorAdapter3x3(rr));
    const Eigen::Map<const Eigen::Matrix<T, 3, 3>> Rp(rp), Rr(rr);
    const Eigen::Matrix<T, 3, 3> R = Rr * Rp;
    const Eigen::Matrix<T, 3, 1> t = Rr * Eigen::Matrix<T, 3, 1>(pose[3], pose[4], pose[5]) +
                                     Eigen::Matrix<T, 3, 1>(rig[3], rig[4], rig[5]);
    T in[kNumIntrinsics];
    for (int k = 0; k < kNumIntrinsics; ++k) in[k] = intrinsics[k];
    if (aspect_ > 0) in[0] = T(aspect_) * intrinsics[1];
    for (size_t i = 0; i < p_.size(); ++i) {
      const Eigen::Matrix<T, 3, 1> pt(T(p_[i].x()), T(p_[i].y()),
                                      T(p_[i].z()) + warp[0] * basis_[i].x() + warp[1] * basis_[i].y());
      const Eigen::Matrix<T, 3, 1> pc = R * pt + t;
      T px[2];
      ProjectToPixel(in, pc.data(), px);
      residual[2 * i] = px[0] - u_[i].x();
      residual[2 * i + 1] = px[1] - u_[i].y();
    }
    return true;
  }
  static ceres::CostFunction* Create(std::vector<Eigen::Vector3d> p, std::vector<Eigen::Vector2d> u,
                                     std::vector<Eigen::Vector2d> basis, double aspect) {
    const int residuals = 2 * static_cast<int>(p.size());
    return new ceres::AutoDiffCostFunction<RightViewError, ceres::DYNAMIC, kNumIntrinsics, 6, 6, 2>(
        new RightViewError(std::move(p), std::move(u), std::move(basis), aspect), residuals);
  }
  std::vector<Eigen::Vector3d> p_;
  std::vector<Eigen::Vector2d> u_, basis_;
  double aspect_;
};


struct JointState {
  std::array<double, kNumIntrinsics> left{}, right{};
  std::array<double, 6> rig{};
  std::vector<std::array<double, 6>> poses;
  std::array<double, 2> warp{0, 0};
  std::vector<std::vector<char>> active_left, active_right;
  bool converged = true;  // the last solve's
  std::string solver_message;
};

// `final_solve` converges tightly; the solves that only decide which pairs and corners to
// keep stop earlier (each next one starts where it ended).
// Records in `s` whether it converged (false: stopped at max_iterations), with the message.
void SolveJoint(const std::vector<StereoPairObservations>& pairs, const std::vector<int>& used,
                const StereoCalibrationOptions& o, const BoardExtent& extent, JointState* s,
                bool final_solve) {
  ceres::Problem problem;
  const double aspect = o.mono.fix_aspect_ratio ? o.mono.aspect_ratio : 0.0;
  const bool warp = o.mono.estimate_board_warp;
  for (int v : used) {
    const auto& p = pairs[v];
    std::vector<Eigen::Vector3d> obj;
    std::vector<Eigen::Vector2d> img;
    for (size_t i = 0; i < p.object_points.size(); ++i)
      if (s->active_left[v][i]) {
        obj.push_back(p.object_points[i]);
        img.push_back(p.left_points[i]);
      }
    std::vector<double*> blocks = {s->left.data(), s->poses[v].data()};
    if (warp) blocks.push_back(s->warp.data());
    problem.AddResidualBlock(ViewReprojectionCost::Create(obj, img, warp, extent, aspect), nullptr, blocks);
    std::vector<Eigen::Vector3d> robj;
    std::vector<Eigen::Vector2d> rimg, basis;
    for (size_t i = 0; i < p.object_points.size(); ++i) {
      if (!s->active_right[v][i]) continue;
      robj.push_back(p.object_points[i]);
      rimg.push_back(p.right_points[i]);
      basis.push_back(extent.WarpBasis(p.object_points[i]));
    }
    problem.AddResidualBlock(RightViewError::Create(robj, rimg, basis, aspect), nullptr, s->right.data(),
                             s->poses[v].data(), s->rig.data(), s->warp.data());
  }
  if (!warp) problem.SetParameterBlockConstant(s->warp.data());
  const std::vector<int> constant = ConstantIntrinsicIndices(o.mono);
  for (double* intr : {s->left.data(), s->right.data()}) {
    if (o.fix_intrinsics) {
      problem.SetParameterBlockConstant(intr);
    } else if (!constant.empty()) {
      problem.SetManifold(intr, new ceres::SubsetManifold(kNumIntrinsics, constant));
    }
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.num_threads = o.mono.threads > 0 ? o.mono.threads : 1;
  so.max_num_iterations = o.mono.max_iterations;
  so.function_tolerance = final_solve ? o.mono.function_tolerance : o.selection_function_tolerance;
  so.gradient_tolerance = final_solve ? o.mono.gradient_tolerance : o.selection_gradient_tolerance;
  so.parameter_tolerance = final_solve ? o.mono.parameter_tolerance : o.selection_parameter_tolerance;
  // Each solve starts near the optimum of the last: a wide trust region saves iterations.
  so.initial_trust_region_radius = 1e8;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  Require(summary.IsSolutionUsable(), "the stereo solver failed: " + summary.message);
  s->converged = summary.termination_type == ceres::CONVERGENCE;
  s->solver_message = summary.message;
}

Camera Model(const Camera& like, const std::array<double, kNumIntrinsics>& p, const MonoCalibrationOptions& o) {
  Camera c(like.width(), like.height(), like.model(), p);
  if (o.fix_aspect_ratio) c.mutable_params()[0] = o.aspect_ratio * p[1];
  return c;
}

// The shared parameters of the joint problem, in the order of its information matrix:
// the left camera's free intrinsics, the right's, the rig (rotation vector, T), the bow.
struct SharedLayout {
  std::vector<int> free_intrinsics;  // camera.h indices (empty with fix_intrinsics)
  int nf = 0, nw = 0;
  int Left(int c) const { return c; }
  int Right(int c) const { return nf + c; }
  int Rig(int k) const { return 2 * nf + k; }
  int Warp(int k) const { return 2 * nf + 6 + k; }
  int Size() const { return 2 * nf + 6 + nw; }
};

SharedLayout Layout(const StereoCalibrationOptions& o) {
  SharedLayout l;
  if (!o.fix_intrinsics) l.free_intrinsics = FreeIntrinsicIndices(o.mono);
  l.nf = static_cast<int>(l.free_intrinsics.size());
  l.nw = o.mono.estimate_board_warp ? 2 : 0;
  return l;
}

// sigma^2 (J^T J)^-1 of the shared parameters (the pairs' poses eliminated by the Schur
// complement), over the used pairs' active corners.
InformationStdDev JointCovariance(const std::vector<StereoPairObservations>& pairs, const std::vector<int>& used,
                                  const StereoCalibrationOptions& o, const BoardExtent& extent, const JointState& s,
                                  const SharedLayout& layout, std::vector<std::string>* names) {
  const int ns = layout.Size();
  Eigen::MatrixXd schur = Eigen::MatrixXd::Zero(ns, ns);
  const double aspect = o.mono.fix_aspect_ratio ? o.mono.aspect_ratio : 0.0;
  double sum_sq = 0;
  int residuals = 0;
  for (int v : used) {
    const auto& p = pairs[v];
    std::vector<Eigen::Vector3d> lobj, robj;
    std::vector<Eigen::Vector2d> limg, rimg, basis;
    for (size_t i = 0; i < p.object_points.size(); ++i) {
      if (s.active_left[v][i]) { lobj.push_back(p.object_points[i]); limg.push_back(p.left_points[i]); }
      if (s.active_right[v][i]) {
        robj.push_back(p.object_points[i]);
        rimg.push_back(p.right_points[i]);
        basis.push_back(extent.WarpBasis(p.object_points[i]));
      }
    }
    const std::unique_ptr<ceres::CostFunction> lc(ViewReprojectionCost::Create(lobj, limg, true, extent, aspect));
    const std::unique_ptr<ceres::CostFunction> rc(RightViewError::Create(robj, rimg, basis, aspect));
    const int ml = lc->num_residuals(), mr = rc->num_residuals(), m = ml + mr;
    Eigen::MatrixXd js = Eigen::MatrixXd::Zero(m, ns);
    Eigen::Matrix<double, Eigen::Dynamic, 6> jp(m, 6);
    {
      std::vector<double> r(ml), ji(ml * kNumIntrinsics), jpose(ml * 6), jw(ml * 2);
      const double* params[3] = {s.left.data(), s.poses[v].data(), s.warp.data()};
      double* jac[3] = {ji.data(), jpose.data(), jw.data()};
      lc->Evaluate(params, r.data(), jac);
      for (int row = 0; row < ml; ++row) {
        sum_sq += r[row] * r[row];
        for (int c = 0; c < layout.nf; ++c) js(row, layout.Left(c)) = ji[row * kNumIntrinsics + layout.free_intrinsics[c]];
        for (int c = 0; c < layout.nw; ++c) js(row, layout.Warp(c)) = jw[row * 2 + c];
        for (int c = 0; c < 6; ++c) jp(row, c) = jpose[row * 6 + c];
      }
    }
    {
      std::vector<double> r(mr), ji(mr * kNumIntrinsics), jpose(mr * 6), jrig(mr * 6), jw(mr * 2);
      const double* params[4] = {s.right.data(), s.poses[v].data(), s.rig.data(), s.warp.data()};
      double* jac[4] = {ji.data(), jpose.data(), jrig.data(), jw.data()};
      rc->Evaluate(params, r.data(), jac);
      for (int row = 0; row < mr; ++row) {
        sum_sq += r[row] * r[row];
        for (int c = 0; c < layout.nf; ++c) js(ml + row, layout.Right(c)) = ji[row * kNumIntrinsics + layout.free_intrinsics[c]];
        for (int c = 0; c < 6; ++c) js(ml + row, layout.Rig(c)) = jrig[row * 6 + c];
        for (int c = 0; c < layout.nw; ++c) js(ml + row, layout.Warp(c)) = jw[row * 2 + c];
        for (int c = 0; c < 6; ++c) jp(ml + row, c) = jpose[row * 6 + c];
      }
    }
    residuals += m;
    const Eigen::Matrix<double, 6, 6> vv = jp.transpose() * jp;
    const Eigen::MatrixXd w = js.transpose() * jp;
    schur += js.transpose() * js - w * vv.ldlt().solve(w.transpose());
  }
  const int num_params = ns + 6 * static_cast<int>(used.size());
  const double sigma2 = sum_sq / std::max(1, residuals - num_params);
  names->clear();
  for (const char* side : {"left ", "right "})
    for (int i : layout.free_intrinsics) names->push_back(std::string(side) + IntrinsicNames()[i]);
  for (const char* n : {"rig rx", "rig ry", "rig rz", "rig tx", "rig ty", "rig tz"}) names->push_back(n);
  if (layout.nw) { names->push_back("board_warp_x"); names->push_back("board_warp_y"); }
  return StdDevFromInformation(schur, sigma2, *names, o.mono.std_dev_options.max_variance_inflation);
}

// The figures reported for one set of shared-parameter values (a solve or a resample):
// both cameras' intrinsics, the rig's rotation vector in degrees, T, and |T|.
std::vector<double> ReportedFigures(const JointState& s) {
  std::vector<double> f(s.left.begin(), s.left.end());
  f.insert(f.end(), s.right.begin(), s.right.end());
  for (int k = 0; k < 3; ++k) f.push_back(s.rig[k] * 180 / M_PI);
  for (int k = 3; k < 6; ++k) f.push_back(s.rig[k]);
  f.push_back(std::sqrt(s.rig[3] * s.rig[3] + s.rig[4] * s.rig[4] + s.rig[5] * s.rig[5]));
  return f;
}
constexpr int kFigures = 2 * kNumIntrinsics + 7;

// The rig's figures' std devs (ReportedFigures' layout from 2 kNumIntrinsics on: the
// rotation vector in degrees, T, |T|) from the shared parameters' covariance: linear in
// everything but |T|, whose gradient is T / |T|.
std::vector<double> RigFiguresFromCovariance(const Eigen::MatrixXd& cov, const SharedLayout& l, const JointState& s) {
  std::vector<double> sd(kFigures - 2 * kNumIntrinsics, 0.0);
  for (int k = 0; k < 3; ++k) sd[k] = std::sqrt(cov(l.Rig(k), l.Rig(k))) * 180 / M_PI;
  for (int k = 3; k < 6; ++k) sd[k] = std::sqrt(cov(l.Rig(k), l.Rig(k)));
  const Eigen::Vector3d t(s.rig[3], s.rig[4], s.rig[5]);
  const Eigen::Vector3d g = t.normalized();
  const Eigen::Matrix3d ct = cov.block(l.Rig(3), l.Rig(3), 3, 3);
  sd[6] = std::sqrt(std::max(0.0, g.dot(ct * g)));
  return sd;
}

// The metric depth step as a bootstrap resample repeats it: the mean neighbour-distance
// error of a state over a (resampled) list of pairs, and the error's slope per unit focal
// scale at the full data's solution (from the step's last secant).
struct MetricResample {
  bool applied = false;
  double slope = 0;
  std::function<double(const JointState&, const std::vector<int>&)> mean_error;
};

// Both std devs of a stereo result: the covariance's, and (when asked) the bootstrap's over
// the used pairs, each resample re-solved from the final state with the pairs and corners
// kept. Where the metric depth step was applied, each resample repeats it to first order:
// its focal lengths are scaled by 1 - e / slope, e the resample's own mean
// neighbour-distance error, so the step's uncertainty is in the focal lengths' std dev.
void ComputeStereoStdDev(const std::vector<StereoPairObservations>& pairs, const std::vector<int>& used,
                         const StereoCalibrationOptions& o, const BoardExtent& extent, const JointState& s,
                         const MetricResample& metric, StereoCalibrationResult* result) {
  const StdDevOptions& so = o.mono.std_dev_options;
  const SharedLayout layout = Layout(o);
  const bool held = o.fix_intrinsics;
  std::vector<std::string> names;
  const InformationStdDev cov = JointCovariance(pairs, used, o, extent, s, layout, &names);
  result->left_std_dev_covariance = CovarianceIntrinsicsStdDev(cov, layout.Left(0), o.mono, held);
  result->right_std_dev_covariance = CovarianceIntrinsicsStdDev(cov, layout.Right(0), o.mono, held);
  const bool cov_ok = cov.undetermined.empty();
  const std::vector<double> rig_cov_sd =
      cov_ok ? RigFiguresFromCovariance(cov.covariance, layout, s) : std::vector<double>(7, 0.0);
  bool rig_determined = true;
  for (int k = 0; k < 6; ++k) rig_determined = rig_determined && cov.status[layout.Rig(k)] == StdDevStatus::kEstimated;
  result->rig_std_dev_covariance_status = rig_determined ? StdDevStatus::kEstimated
                                          : cov_ok     ? StdDevStatus::kNotComputed
                                                       : StdDevStatus::kUndetermined;
  result->rotation_std_deg_covariance = Eigen::Vector3d(rig_cov_sd[0], rig_cov_sd[1], rig_cov_sd[2]);
  result->translation_std_covariance = Eigen::Vector3d(rig_cov_sd[3], rig_cov_sd[4], rig_cov_sd[5]);
  result->baseline_std_covariance = rig_cov_sd[6];
  AddInformationWarnings(cov, "pairs", true, &result->warnings);
  if (so.method == StdDevMethod::kCovariance) {
    result->std_dev_method = kCovarianceStdDevMethod;
    result->left_std_dev = result->left_std_dev_covariance;
    result->right_std_dev = result->right_std_dev_covariance;
    result->rotation_std_deg = result->rotation_std_deg_covariance;
    result->translation_std = result->translation_std_covariance;
    result->baseline_std = result->baseline_std_covariance;
    result->rig_std_dev_status = result->rig_std_dev_covariance_status;
    return;
  }
  const int n = static_cast<int>(used.size());
  StereoCalibrationOptions resample_options = o;
  resample_options.mono = ResampleOptions(o.mono);
  // Each resample's cameras, rig and board poses are kept too (the projection uncertainty
  // carries them).
  const BootstrapSettings settings = BootstrapSettingsOf(so, n);
  std::vector<StereoBootstrapResample> kept(settings.samples);
  const BootstrapRun run = RunBootstrap(
      n, settings, [&](size_t draw, const std::vector<int>& counts, std::vector<double>* figures) {
        std::vector<int> resample;
        for (int k = 0; k < n; ++k)
          for (int c = 0; c < counts[k]; ++c) resample.push_back(used[k]);
        JointState copy = s;
        SolveJoint(pairs, resample, resample_options, extent, &copy, true);
        if (metric.applied) {
          const double scale = 1.0 - metric.mean_error(copy, resample) / metric.slope;
          Require(std::isfinite(scale), "the resample's metric depth step failed");  // left out
          for (int k = 0; k < 2; ++k) {
            copy.left[k] *= scale;
            copy.right[k] *= scale;
          }
        }
        *figures = ReportedFigures(copy);
        StereoBootstrapResample& k = kept[draw];
        k.pair_counts.assign(pairs.size(), 0);
        for (int i = 0; i < n; ++i) k.pair_counts[used[i]] = counts[i];
        k.left = copy.left;
        k.right = copy.right;
        if (o.mono.fix_aspect_ratio) {
          k.left[0] = o.mono.aspect_ratio * copy.left[1];
          k.right[0] = o.mono.aspect_ratio * copy.right[1];
        }
        k.T_right_left = FromRotationVectorTranslation(copy.rig);
        for (const auto& p : copy.poses) k.T_left_target.push_back(FromRotationVectorTranslation(p));
        return copy.converged;
      });
  for (size_t draw : run.solved_draws) result->bootstrap_resamples.push_back(std::move(kept[draw]));
  const std::vector<std::vector<double>>& good = run.figures;
  result->std_dev_method = BootstrapStdDevMethod(
      "pairs", good.size(), n, so.seed, metric.applied ? "; each repeats the metric depth step to first order" : "");
  result->left_std_dev = result->right_std_dev = HeldIntrinsicsStdDev(o.mono, held);
  if (!AddBootstrapRunWarnings(run, true, &result->warnings)) {
    result->bootstrap_resamples.clear();
    return;
  }
  const std::vector<double> sd = ColumnStdDev(good);
  result->left_std_dev = BootstrapIntrinsicsStdDev(sd, 0, result->left_std_dev_covariance, o.mono, held);
  result->right_std_dev = BootstrapIntrinsicsStdDev(sd, kNumIntrinsics, result->right_std_dev_covariance, o.mono, held);
  result->rotation_std_deg = Eigen::Vector3d(sd[24], sd[25], sd[26]);
  result->translation_std = Eigen::Vector3d(sd[27], sd[28], sd[29]);
  result->baseline_std = sd[30];
  result->rig_std_dev_status = result->rig_std_dev_covariance_status == StdDevStatus::kUndetermined
                                   ? StdDevStatus::kUndetermined
                                   : StdDevStatus::kEstimated;
  // Disagreement, over every figure both methods estimate.
  StdDevComparison comparison;
  comparison.AddIntrinsics("left ", result->left_std_dev, result->left_std_dev_covariance);
  comparison.AddIntrinsics("right ", result->right_std_dev, result->right_std_dev_covariance);
  const bool rig_compared = result->rig_std_dev_status == StdDevStatus::kEstimated &&
                            result->rig_std_dev_covariance_status == StdDevStatus::kEstimated;
  const char* rig_names[] = {"rotation x", "rotation y", "rotation z", "T x", "T y", "T z", "baseline"};
  for (int k = 0; k < 7; ++k)
    comparison.Add(rig_names[k], sd[2 * kNumIntrinsics + k], rig_cov_sd[k], rig_compared);
  const std::string w = comparison.Warning(so.disagreement_factor);
  if (!w.empty()) result->warnings.push_back(w);
}

}  // namespace

double RigidPairRms(const Camera& left, const Camera& right, const Rigid3& T_right_left,
                    const std::vector<Eigen::Vector3d>& obj, const std::vector<Eigen::Vector2d>& lp,
                    const std::vector<Eigen::Vector2d>& rp, Rigid3* T_left_target) {
  std::array<double, 6> pose = ToRotationVectorTranslation(SolveTargetPose(left, obj, lp));
  std::array<double, 6> rig = ToRotationVectorTranslation(T_right_left);
  std::array<double, kNumIntrinsics> rin = right.params();
  std::array<double, 2> warp{0, 0};
  std::array<double, kNumIntrinsics> lin = left.params();
  ceres::Problem problem;
  problem.AddResidualBlock(ViewReprojectionCost::Create(obj, lp, false, BoardExtent(), 0.0), nullptr, lin.data(),
                           pose.data());
  problem.AddResidualBlock(
      RightViewError::Create(obj, rp, std::vector<Eigen::Vector2d>(obj.size(), Eigen::Vector2d::Zero()), 0.0),
      nullptr, rin.data(), pose.data(), rig.data(), warp.data());
  problem.SetParameterBlockConstant(lin.data());
  problem.SetParameterBlockConstant(rin.data());
  problem.SetParameterBlockConstant(rig.data());
  problem.SetParameterBlockConstant(warp.data());
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.logging_type = ceres::SILENT;
  so.max_num_iterations = 50;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (T_left_target) *T_left_target = FromRotationVectorTranslation(pose);
  return std::sqrt(2 * summary.final_cost / (2.0 * obj.size()));
}

namespace {

// Mean, mean absolute and RMS of errors (0 for none).
void ErrorStats(const std::vector<double>& e, double* mean, double* mae, double* rms) {
  double sum = 0, abs_sum = 0, sq = 0;
  for (double x : e) {
    sum += x;
    abs_sum += std::abs(x);
    sq += x * x;
  }
  const double n = std::max<size_t>(1, e.size());
  *mean = sum / n;
  *mae = abs_sum / n;
  *rms = std::sqrt(sq / n);
}

// One stereo solve's working state: the pairs (right views renumbered where needed), each
// pair's rig from its two views alone, the joint parameters, and the result being filled.
struct StereoSolve {
  std::vector<StereoPairObservations> work;
  stereo_stages::PairRigs rigs;
  double view_noise_px = 0;  // MedianOwnViewRms at the start
  BoardExtent extent = BoardExtent::Empty();
  JointState s;
  StereoCalibrationResult result;
};

// The start: rigs per pair, the medoid rig, consistent numbering, and the joint state at
// the medoid rig with every corner active.
StereoSolve StartStereoSolve(const std::vector<StereoPairObservations>& pairs, const Camera& left,
                             const Camera& right, const StereoCalibrationOptions& o) {
  Require(pairs.size() >= 3, "only " + std::to_string(pairs.size()) +
                                 " image pairs show the target in both cameras; stereo calibration needs at least 3");
  StereoSolve st;
  st.work = pairs;
  const size_t n = pairs.size();
  st.rigs = stereo_stages::RigsFromEachCamera(st.work, left, right);
  Rigid3 rig0 = stereo_stages::MedoidRig(st.rigs.T_right_left);
  st.result.pairs.resize(n);
  for (size_t v = 0; v < n; ++v) {
    st.result.pairs[v].left_file = pairs[v].left_file;
    st.result.pairs[v].right_file = pairs[v].right_file;
  }
  if (o.reject_inconsistent_pairs) {
    const auto renumbered = stereo_stages::RenumberReversedRightViews(left, right, rig0, &st.work, &st.rigs);
    for (int v : renumbered) st.result.pairs[v].right_renumbered = true;
    if (!renumbered.empty()) rig0 = stereo_stages::MedoidRig(st.rigs.T_right_left);
  }
  st.s.left = left.params();
  st.s.right = right.params();
  st.s.rig = ToRotationVectorTranslation(rig0);
  for (size_t v = 0; v < n; ++v) {
    st.s.poses.push_back(ToRotationVectorTranslation(st.rigs.T_left_target[v]));
    st.s.active_left.emplace_back(st.work[v].object_points.size(), 1);
    st.s.active_right.emplace_back(st.work[v].object_points.size(), 1);
  }
  // Over every pair's points, as the mono calibration's: with partial views (boards with
  // ids) the first pair need not span the board.
  for (const auto& pair : st.work)
    for (const auto& p : pair.object_points) st.extent.Include(p);
  st.view_noise_px = stereo_stages::MedianOwnViewRms(st.work, left, right, st.rigs);
  return st;
}

// Residual norms of every corner of pair v under the given cameras and rig, with the
// pair's board pose and the bow of the joint state.
void CornerErrors(const StereoSolve& st, const Camera& l, const Camera& r, const Rigid3& rg, int v,
                  std::vector<double>* el, std::vector<double>* er) {
  const Rigid3 tl = FromRotationVectorTranslation(st.s.poses[v]);
  const auto& pair = st.work[v];
  for (size_t i = 0; i < pair.object_points.size(); ++i) {
    const Eigen::Vector3d p = st.extent.Warped(pair.object_points[i], Eigen::Vector2d(st.s.warp[0], st.s.warp[1]));
    el->push_back((l.Project(tl * p) - pair.left_points[i]).norm());
    er->push_back((r.Project(rg * (tl * p)) - pair.right_points[i]).norm());
  }
}

// How well one board pose explains both views of each pair (and each pair's epipolar RMS,
// into the reports), then the gate. Pairs in the solve already have their best pose
// (`solved`); the others get one fitted (RigidPairRms).
std::vector<int> GatePairs(StereoSolve* st, const Camera& l, const Camera& r, const Rigid3& rg, bool solved,
                           const StereoCalibrationOptions& o) {
  std::vector<double> errors;
  for (size_t v = 0; v < st->work.size(); ++v) {
    auto& rep = st->result.pairs[v];
    const auto& pair = st->work[v];
    rep.epipolar_rms_px = EpipolarRms(l, r, rg, pair.left_points, pair.right_points);
    if (solved && rep.used) {
      std::vector<double> el, er;
      CornerErrors(*st, l, r, rg, static_cast<int>(v), &el, &er);
      double sq = 0;
      for (size_t i = 0; i < el.size(); ++i) sq += el[i] * el[i] + er[i] * er[i];
      rep.rigid_rms_px = std::sqrt(sq / (2.0 * el.size()));
    } else {
      rep.rigid_rms_px = RigidPairRms(l, r, rg, pair.object_points, pair.left_points, pair.right_points);
    }
    errors.push_back(rep.rigid_rms_px);
  }
  return stereo_stages::GateSimultaneousPairs(errors, st->view_noise_px, o, &st->result.pairs);
}

void SolvePairs(StereoSolve* st, const std::vector<int>& set, const StereoCalibrationOptions& o,
                bool final_solve = false) {
  Require(set.size() >= 3, "only " + std::to_string(set.size()) +
                               " image pairs are consistent (simultaneous); stereo calibration needs at least 3");
  SolveJoint(st->work, set, o, st->extent, &st->s, final_solve);
}

std::tuple<Camera, Camera, Rigid3> CurrentRig(const StereoSolve& st, const Camera& left, const Camera& right,
                                              const StereoCalibrationOptions& o) {
  return std::make_tuple(Model(left, st.s.left, o.mono), Model(right, st.s.right, o.mono),
                         FromRotationVectorTranslation(st.s.rig));
}

// Which pairs: gate at the starting rig, solve, re-gate with the solved rig, until the set
// is stable (at most 5 rounds).
std::vector<int> SelectSimultaneousPairs(StereoSolve* st, const Camera& left, const Camera& right,
                                         const StereoCalibrationOptions& o) {
  std::vector<int> used = GatePairs(st, left, right, FromRotationVectorTranslation(st->s.rig), false, o);
  for (int round = 0; round < 5; ++round) {
    SolvePairs(st, used, o);
    const auto [l, r, rg] = CurrentRig(*st, left, right, o);
    const std::vector<int> again = GatePairs(st, l, r, rg, true, o);
    if (again == used) break;
    used = again;
    if (round == 4) SolvePairs(st, used, o);
  }
  return used;
}

// Corner outliers over both cameras' corners in the used pairs (RejectCornerOutliers, the
// camera solver's rule), re-solving after each round that rejected any.
void RejectStereoCornerOutliers(StereoSolve* st, const std::vector<int>& used, const Camera& left,
                                const Camera& right, const StereoCalibrationOptions& o) {
  for (int round = 0; o.mono.outlier_sigmas > 0 && round < o.mono.max_outlier_rounds; ++round) {
    const auto [l, r, rg] = CurrentRig(*st, left, right, o);
    std::vector<std::vector<double>> errors;
    std::vector<std::vector<char>*> active;
    for (int v : used) {
      std::vector<double> el, er;
      CornerErrors(*st, l, r, rg, v, &el, &er);
      errors.push_back(std::move(el));
      errors.push_back(std::move(er));
      active.push_back(&st->s.active_left[v]);
      active.push_back(&st->s.active_right[v]);
    }
    const auto rejected = RejectCornerOutliers(errors, active, {o.mono.outlier_sigmas, o.mono.outlier_floor_px, 6});
    st->result.corners_rejected += static_cast<int>(rejected.size());
    if (rejected.empty()) break;
    SolvePairs(st, used, o);
  }
}

// The used pairs' mean neighbour-distance error (NeighbourDistanceErrors, the definition
// `check stereo` uses) under a joint state, over the neighbours whose four corners are
// kept, with each pair's board pose from the joint solve (0 for none).
double MeanDistanceError(const std::vector<StereoPairObservations>& work, const stereo_stages::PairNeighbours& nb,
                         const Camera& left, const Camera& right, const StereoCalibrationOptions& o,
                         const JointState& state, const std::vector<int>& set) {
  const Camera l = Model(left, state.left, o.mono), r = Model(right, state.right, o.mono);
  const Rigid3 rg = FromRotationVectorTranslation(state.rig);
  double sum = 0;
  int count = 0;
  for (int v : set) {
    std::vector<std::pair<int, int>> kept;
    for (const auto& [a, b] : nb.per_pair[v])
      if (state.active_left[v][a] && state.active_left[v][b] && state.active_right[v][a] && state.active_right[v][b])
        kept.emplace_back(a, b);
    for (double e : NeighbourDistanceErrors({l, r, rg}, FromRotationVectorTranslation(state.poses[v]),
                                            work[v].object_points, work[v].left_points, work[v].right_points, kept)) {
      sum += e;
      ++count;
    }
  }
  return count > 0 ? sum / count : 0.0;
}

// Metric depth: the reprojection error hardly constrains a common scale of the focal
// lengths (the rig's depth against its width), which the triangulated neighbour distances
// of the calibration pairs do. Scale both cameras' fx, fy until those distances match the
// target's on average (secant steps; the mean error is nearly linear in the scale), the
// other parameters re-solved with the focal lengths held. Returns what a bootstrap
// resample needs to repeat the step.
MetricResample ApplyMetricDepthStep(StereoSolve* st, const std::vector<int>& used, const Camera& left,
                                    const Camera& right, const StereoCalibrationOptions& o,
                                    StereoRig* before_metric) {
  StereoCalibrationResult& result = st->result;
  JointState& s = st->s;
  const auto neighbours = std::make_shared<stereo_stages::PairNeighbours>(stereo_stages::NeighboursOfEachPair(st->work));
  const std::vector<StereoPairObservations>* work = &st->work;
  auto mean_distance_error_of = [work, neighbours, left, right, o](const JointState& state,
                                                                   const std::vector<int>& set) {
    return MeanDistanceError(*work, *neighbours, left, right, o, state, set);
  };
  auto mean_distance_error = [&]() { return mean_distance_error_of(s, used); };
  const std::array<double, kNumIntrinsics> base_left = s.left, base_right = s.right;
  if (before_metric) {
    const auto [l, r, rg] = CurrentRig(*st, left, right, o);
    *before_metric = {l, r, rg};
  }
  result.metric_computed = true;
  StereoCalibrationOptions held = o;
  held.mono.fix_focal_length = true;
  auto solve_at = [&](double scale, bool final_solve) {
    for (int k = 0; k < 2; ++k) {
      s.left[k] = base_left[k] * scale;
      s.right[k] = base_right[k] * scale;
    }
    SolveJoint(st->work, used, held, st->extent, &s, final_solve);
    return mean_distance_error();
  };
  result.metric_bias_before = mean_distance_error();
  const double tolerance = o.metric_tolerance * neighbours->spacing;  // target unit
  // Probes stop early; the solve at the chosen scale converges tightly.
  double k0 = 1.0, e0 = result.metric_bias_before, k1 = 1.0 + o.metric_scale_step, e1 = solve_at(k1, false);
  for (int it = 0; it < 4 && e1 != e0; ++it) {
    const double k2 = std::clamp(k1 - e1 * (k1 - k0) / (e1 - e0), 1 - o.metric_max_scale, 1 + o.metric_max_scale);
    k0 = k1;
    e0 = e1;
    k1 = k2;
    e1 = solve_at(k1, true);
    if (std::abs(e1) <= tolerance) break;
  }
  const bool at_limit = std::abs(k1 - 1) >= o.metric_max_scale * (1 - 1e-9);
  if (std::abs(e1) > 10 * tolerance || at_limit) {
    // No scale matches the spacing (too little depth in the pairs, or a wrong target
    // size): keep the reprojection optimum and say so.
    char buf[200];
    std::snprintf(buf, sizeof(buf),
                  "metric depth step not applied: no focal scale within %.0f%% brings the mean "
                  "neighbour-distance error (%+.4f) to zero",
                  100 * o.metric_max_scale, result.metric_bias_before);
    result.metric_note = buf;
    for (int k = 0; k < 2; ++k) {
      s.left[k] = base_left[k];
      s.right[k] = base_right[k];
    }
    SolveJoint(st->work, used, o, st->extent, &s, true);  // the focal lengths free again
    e1 = mean_distance_error();
    k1 = 1.0;
  }
  result.focal_scale = k1;
  result.metric_bias_after = e1;
  const double slope = k1 != k0 ? (e1 - e0) / (k1 - k0) : 0.0;
  MetricResample resample;
  if (k1 != 1.0 && std::isfinite(slope) && slope != 0.0) resample = {true, slope, mean_distance_error_of};
  return resample;
}

// The board pose that fits one view best under a camera and the bow (both held), from the
// view's PnP pose: a rejected pair's views each have their own, under the final cameras.
Rigid3 BestViewPose(const Camera& camera, const std::vector<Eigen::Vector3d>& obj,
                    const std::vector<Eigen::Vector2d>& img, const BoardExtent& extent,
                    std::array<double, 2> warp, bool with_warp) {
  std::array<double, 6> pose = ToRotationVectorTranslation(SolveTargetPose(camera, obj, img));
  std::array<double, kNumIntrinsics> intrinsics = camera.params();
  ceres::Problem problem;
  std::vector<double*> blocks = {intrinsics.data(), pose.data()};
  if (with_warp) blocks.push_back(warp.data());
  problem.AddResidualBlock(ViewReprojectionCost::Create(obj, img, with_warp, extent, 0.0), nullptr, blocks);
  problem.SetParameterBlockConstant(intrinsics.data());
  if (with_warp) problem.SetParameterBlockConstant(warp.data());
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.logging_type = ceres::SILENT;
  so.max_num_iterations = 50;
  so.function_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  return FromRotationVectorTranslation(pose);
}

// The result's cameras, rig, matrices and bow from the joint state, and every pair's
// reprojection RMS under the final cameras: used pairs under the joint solve's board pose
// and the rig (the errors rms_px is made of), rejected pairs with each view under its own
// best board pose (BestViewPose; no rig joins them).
void FinishStereoResult(StereoSolve* st, const Camera& left, const Camera& right,
                        const StereoCalibrationOptions& o) {
  StereoCalibrationResult& result = st->result;
  const JointState& s = st->s;
  result.left = Model(left, s.left, o.mono);
  result.right = Model(right, s.right, o.mono);
  result.T_right_left = FromRotationVectorTranslation(s.rig);
  result.E = EssentialMatrix(result.T_right_left);
  result.F = FundamentalMatrix(result.left, result.right, result.T_right_left);
  result.board_warp = Eigen::Vector2d(s.warp[0], s.warp[1]);
  result.board_warp_estimated = o.mono.estimate_board_warp;
  double total = 0;
  int count = 0;
  for (size_t v = 0; v < st->work.size(); ++v) {
    auto& rep = result.pairs[v];
    const auto& pair = st->work[v];
    Rigid3 tl, tr;
    if (rep.used) {
      tl = FromRotationVectorTranslation(s.poses[v]);
      tr = result.T_right_left * tl;
    } else {
      // Not the poses the pairs started from: those belong to the starting cameras.
      tl = BestViewPose(result.left, pair.object_points, pair.left_points, st->extent, s.warp,
                        o.mono.estimate_board_warp);
      tr = BestViewPose(result.right, pair.object_points, pair.right_points, st->extent, s.warp,
                        o.mono.estimate_board_warp);
    }
    result.T_left_target.push_back(tl);
    double sl = 0, sr = 0;
    int nl = 0, nr = 0;
    for (size_t i = 0; i < pair.object_points.size(); ++i) {
      const Eigen::Vector3d p = st->extent.Warped(pair.object_points[i], Eigen::Vector2d(s.warp[0], s.warp[1]));
      const double dl = (result.left.Project(tl * p) - pair.left_points[i]).squaredNorm();
      const double dr = (result.right.Project(tr * p) - pair.right_points[i]).squaredNorm();
      if (s.active_left[v][i]) { sl += dl; ++nl; } else if (rep.used) rep.left_rejected.push_back(static_cast<int>(i));
      if (s.active_right[v][i]) { sr += dr; ++nr; } else if (rep.used) rep.right_rejected.push_back(static_cast<int>(i));
    }
    rep.left_rms_px = std::sqrt(sl / std::max(1, nl));
    rep.right_rms_px = std::sqrt(sr / std::max(1, nr));
    if (rep.used) {
      total += sl + sr;
      count += nl + nr;
      ++result.pairs_used;
    }
  }
  result.rms_px = std::sqrt(total / std::max(1, count));
  result.converged = s.converged;
  result.solver_message = s.solver_message;
  if (!result.converged)
    result.warnings.push_back("the stereo solver did not converge (" + result.solver_message +
                              "): the result may be off its optimum; raise max_iterations or check the pairs");
}

// The calibration proper, in its stages; with the metric step on, `before_metric` (if
// given) receives the cameras and rig at the reprojection optimum, before the step.
StereoCalibrationResult SolveStereo(const std::vector<StereoPairObservations>& pairs, const Camera& left,
                                    const Camera& right, const StereoCalibrationOptions& o, StereoRig* before_metric) {
  StereoSolve st = StartStereoSolve(pairs, left, right, o);
  const bool metric = o.metric_focal_scale && !o.fix_intrinsics;
  std::vector<int> used = SelectSimultaneousPairs(&st, left, right, o);
  RejectStereoCornerOutliers(&st, used, left, right, o);
  {
    // Every pair's report under the final rig (the set is kept).
    const auto [l, r, rg] = CurrentRig(st, left, right, o);
    used = GatePairs(&st, l, r, rg, true, o);
    SolvePairs(&st, used, o, !metric);  // the metric step re-solves tightly
  }
  MetricResample metric_resample;
  if (metric) metric_resample = ApplyMetricDepthStep(&st, used, left, right, o, before_metric);
  FinishStereoResult(&st, left, right, o);
  if (st.view_noise_px > 0 && st.result.rms_px > o.misfit_warning_factor * st.view_noise_px) {
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  "the rig fits its pairs with RMS %.2f px, %.0fx the %.2f px of each view under its own board pose: "
                  "the pairs kept are not all simultaneous (a hand-held board moving between the two exposures) or "
                  "a camera moved during the capture; its figures are not to be trusted (see the pairs' rigid RMS)",
                  st.result.rms_px, st.result.rms_px / st.view_noise_px, st.view_noise_px);
    st.result.warnings.push_back(buf);
  }
  if (o.mono.compute_std_dev)
    ComputeStereoStdDev(st.work, used, o, st.extent, st.s, metric_resample, &st.result);
  return st.result;
}

// The metric depth step's k-fold cross-validation: contiguous blocks of pairs (captured in
// sequence, so a fold is held out like a later session would be). The starting cameras
// come from all pairs; every fold's joint solve re-estimates everything from its own
// pairs, and both rigs, without and with the step, are checked on the same held-out pairs.
struct MetricCrossValidationRun {
  MetricCrossValidation cv;
  std::string failures;  // the folds whose solve failed ("fold k: why; ...")
  bool checked = false;  // some held-out distance was measured with and without the step
};
MetricCrossValidationRun CrossValidateMetricStep(const std::vector<StereoPairObservations>& pairs,
                                                 const Camera& left, const Camera& right,
                                                 const StereoCalibrationOptions& o) {
  const int k = o.metric_cv_folds, n = static_cast<int>(pairs.size());
  MetricCrossValidationRun run;
  MetricCrossValidation& cv = run.cv;
  std::string* failures = &run.failures;
  cv.folds.resize(k);
  StereoCalibrationOptions fold_options = o;  // the folds need the rigs, not their std devs
  fold_options.mono.compute_std_dev = false;
  std::vector<std::vector<double>> with_errors(k), without_errors(k);
  std::vector<std::string> failed(k);
  ParallelFor(k, o.mono.threads > 0 ? o.mono.threads : DefaultThreadCount(), [&](size_t f) {
    const int begin = static_cast<int>(f) * n / k, end = (static_cast<int>(f) + 1) * n / k;
    std::vector<StereoPairObservations> train, test;
    for (int i = 0; i < n; ++i) (i >= begin && i < end ? test : train).push_back(pairs[i]);
    try {
      StereoRig before;
      const StereoCalibrationResult r = SolveStereo(train, left, right, fold_options, &before);
      // Both rigs on the same held-out pairs: those one board pose fits under the rig
      // without the step (the gate of `check stereo`).
      const DistanceCheck co = CheckNeighbourDistances(before, test);
      std::vector<StereoPairObservations> checked;
      for (const auto& p : co.pairs)
        for (const auto& t : test)
          if (t.left_file == p.left_file && t.right_file == p.right_file) checked.push_back(t);
      const DistanceCheck cw = CheckNeighbourDistances({r.left, r.right, r.T_right_left}, checked, 1e300);
      MetricFold& fold = cv.folds[f];
      fold.train_pairs = static_cast<int>(train.size());
      fold.test_pairs_checked = cw.pairs_checked;
      fold.focal_scale = r.focal_scale;
      with_errors[f] = cw.errors;
      without_errors[f] = co.errors;
      fold.test_distances = static_cast<int>(co.errors.size());
      for (size_t i = 0; i < co.pairs.size() && i < cw.pairs.size(); ++i)
        if (co.pairs[i].left_file == cw.pairs[i].left_file && co.pairs[i].right_file == cw.pairs[i].right_file)
          fold.pairs.push_back({co.pairs[i].left_file, co.pairs[i].right_file, co.pairs[i].mean_error,
                                cw.pairs[i].mean_error, co.pairs[i].mean_abs_error, cw.pairs[i].mean_abs_error});
      ErrorStats(cw.errors, &fold.bias_with, &fold.mae_with, &fold.rms_with);
      ErrorStats(co.errors, &fold.bias_without, &fold.mae_without, &fold.rms_without);
    } catch (const Error& e) {
      failed[f] = e.what();
    }
  });
  for (int f = 0; f < k; ++f)
    if (!failed[f].empty()) *failures += (failures->empty() ? "" : "; ") + ("fold " + std::to_string(f + 1) + ": " + failed[f]);
  std::vector<double> all_with, all_without;
  for (int f = 0; f < k; ++f) {
    all_with.insert(all_with.end(), with_errors[f].begin(), with_errors[f].end());
    all_without.insert(all_without.end(), without_errors[f].begin(), without_errors[f].end());
    const MetricFold& fold = cv.folds[f];
    if (fold.test_distances > 0 && std::abs(fold.bias_with) < std::abs(fold.bias_without)) ++cv.folds_helped;
  }
  ErrorStats(all_with, &cv.bias_with, &cv.mae_with, &cv.rms_with);
  ErrorStats(all_without, &cv.bias_without, &cv.mae_without, &cv.rms_without);
  run.checked = !all_with.empty() && !all_without.empty();
  cv.helps = failures->empty() && run.checked && std::abs(cv.bias_with) < std::abs(cv.bias_without) &&
             2 * cv.folds_helped > k;
  return run;
}

}  // namespace

StereoCalibrationResult CalibrateStereo(const std::vector<StereoPairObservations>& pairs,
                                        const Camera& left, const Camera& right,
                                        const StereoCalibrationOptions& o) {
  o.Check();
  const bool metric = o.metric_focal_scale && !o.fix_intrinsics;
  if (!metric || o.metric_cv_folds == 0) return SolveStereo(pairs, left, right, o, nullptr);
  StereoCalibrationOptions without = o;
  without.metric_focal_scale = false;
  const int k = o.metric_cv_folds, n = static_cast<int>(pairs.size());
  char buf[400];
  if (n < k * o.metric_min_pairs_per_fold) {
    StereoCalibrationResult r = SolveStereo(pairs, left, right, without, nullptr);
    std::snprintf(buf, sizeof(buf),
                  "metric depth step not applied: %d pairs are too few to cross-validate it (%d folds of at least "
                  "%d pairs)",
                  n, k, o.metric_min_pairs_per_fold);
    r.metric_note = buf;
    return r;
  }
  const MetricCrossValidationRun run = CrossValidateMetricStep(pairs, left, right, o);
  const MetricCrossValidation& cv = run.cv;
  StereoCalibrationResult r = SolveStereo(pairs, left, right, cv.helps ? o : without, nullptr);
  if (!run.failures.empty()) {
    r.metric_note = "metric depth step not applied: its cross-validation failed (" + run.failures + ")";
  } else if (!run.checked) {
    r.metric_note = "metric depth step not applied: no held-out pair of the cross-validation is consistent";
  } else if (!cv.helps) {
    std::snprintf(buf, sizeof(buf),
                  "metric depth step not applied: in %d-fold cross-validation it did not help held-out pairs "
                  "(neighbour-distance bias %+.4f with, %+.4f without; MAE %.4f with, %.4f without; |bias| smaller "
                  "with it in %d of %d folds)",
                  k, cv.bias_with, cv.bias_without, cv.mae_with, cv.mae_without, cv.folds_helped, k);
    r.metric_note = buf;
  }
  r.metric_cv = cv;
  return r;
}

}  // namespace flexvi
