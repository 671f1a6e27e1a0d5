#include "flexvi/calib/mono_calibration.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "flexvi/calib/corner_outliers.h"
#include "flexvi/calib/mono_stages.h"
#include "flexvi/calib/reprojection_cost.h"
#include "flexvi/core/error.h"
#include "flexvi/core/parallel.h"

namespace flexvi {

const std::array<const char*, kNumIntrinsics>& IntrinsicNames() {
  static const std::array<const char*, kNumIntrinsics> names = {
      "fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"};
  return names;
}

const char* StdDevMethodName(StdDevMethod m) {
  return m == StdDevMethod::kBootstrap ? "bootstrap" : "covariance";
}

const char* StdDevStatusName(StdDevStatus s) {
  switch (s) {
    case StdDevStatus::kEstimated: return "estimated";
    case StdDevStatus::kFixed: return "fixed";
    case StdDevStatus::kUndetermined: return "not determined by the data";
    case StdDevStatus::kNotComputed: break;
  }
  return "not computed";
}

void StdDevOptions::Check() const {
  Require(method == StdDevMethod::kCovariance || bootstrap_samples >= 10,
          "the bootstrap needs at least 10 resamples");
  Require(disagreement_factor > 1 && max_variance_inflation > 1,
          "std dev disagreement factor and variance inflation limit must be above 1");
  Require(threads >= 0, "std dev threads must not be negative");
  Require(resample_function_tolerance > 0 && resample_function_tolerance < 1e-3,
          "resample tolerance must be in (0, 1e-3)");
  Require(resample_trust_region_radius > 0 && resample_trust_region_radius <= 1e16,
          "resample trust region radius must be in (0, 1e16]");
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

InformationStdDev StdDevFromInformation(const Eigen::MatrixXd& info, double sigma2,
                                        const std::vector<std::string>& names, double max_inflation) {
  const int n = static_cast<int>(info.rows());
  InformationStdDev out;
  out.std_dev.assign(n, 0.0);
  out.status.assign(n, StdDevStatus::kEstimated);
  out.covariance = Eigen::MatrixXd::Zero(n, n);
  if (n == 0) return out;
  // Scaled to unit diagonal, so that units (pixels against unitless k) do not decide.
  Eigen::VectorXd scale(n);
  for (int i = 0; i < n; ++i) scale(i) = info(i, i) > 0 ? 1.0 / std::sqrt(info(i, i)) : 0.0;
  const Eigen::MatrixXd c = scale.asDiagonal() * info * scale.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(c);
  const Eigen::VectorXd& lambda = eig.eigenvalues();  // ascending
  // A direction whose information is below 1e-12 of the unit diagonal is not determined
  // (double rounding of J^T J reaches about 1e-14).
  std::vector<bool> undetermined(n, false);
  for (int i = 0; i < n; ++i) undetermined[i] = info(i, i) <= 0;
  for (int k = 0; k < n; ++k) {
    if (lambda(k) > 1e-12) break;
    for (int i = 0; i < n; ++i)
      if (std::abs(eig.eigenvectors()(i, k)) > 0.2) undetermined[i] = true;
  }
  if (std::any_of(undetermined.begin(), undetermined.end(), [](bool u) { return u; })) {
    for (int i = 0; i < n; ++i) {
      out.status[i] = undetermined[i] ? StdDevStatus::kUndetermined : StdDevStatus::kNotComputed;
      if (undetermined[i]) out.undetermined.push_back(names[i]);
    }
    return out;
  }
  const Eigen::MatrixXd c_inv = eig.eigenvectors() * lambda.cwiseInverse().asDiagonal() *
                                eig.eigenvectors().transpose();
  out.covariance = sigma2 * scale.asDiagonal() * c_inv * scale.asDiagonal();
  for (int i = 0; i < n; ++i) {
    out.std_dev[i] = std::sqrt(std::max(0.0, out.covariance(i, i)));
    // c_inv(i, i) is the variance inflation: 1 / (1 - R^2) of i on the others.
    if (c_inv(i, i) > max_inflation) {
      int partner = -1;
      double best = 0;
      for (int j = 0; j < n; ++j) {
        if (j == i) continue;
        const double rho = std::abs(c_inv(i, j)) / std::sqrt(c_inv(i, i) * c_inv(j, j));
        if (rho > best) { best = rho; partner = j; }
      }
      char buf[200];
      std::snprintf(buf, sizeof(buf), "%s (variance inflation %.2g; correlation %.5f with %s)", names[i].c_str(),
                    c_inv(i, i), best, partner >= 0 ? names[partner].c_str() : "-");
      out.over_parameterised.push_back(buf);
    }
  }
  return out;
}

std::string DisagreementWarning(const std::vector<std::string>& names, const std::vector<double>& method_sd,
                                const std::vector<double>& cov_sd, const std::vector<bool>& compare,
                                double factor) {
  std::string list;
  double lo = 1e300, hi = 0;
  for (size_t i = 0; i < names.size(); ++i) {
    if (!compare[i] || cov_sd[i] <= 0) continue;
    const double ratio = method_sd[i] / cov_sd[i];
    if (ratio <= factor && ratio >= 1 / factor) continue;
    list += (list.empty() ? "" : ", ") + names[i];
    lo = std::min(lo, ratio);
    hi = std::max(hi, ratio);
  }
  if (list.empty()) return "";
  char buf[160];
  std::snprintf(buf, sizeof(buf), " are %.2g to %.2gx the covariance's", lo, hi);
  return "the bootstrap std devs of " + list + buf +
         " (which assumes independent corner noise): the bootstrap's std_dev stands, "
         "std_dev_covariance is beside it";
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

BootstrapSettings BootstrapSettingsOf(const StdDevOptions& so, int n) {
  BootstrapSettings b;
  b.samples = so.bootstrap_samples;
  b.seed = so.seed;
  b.min_distinct = std::min(n, 3);
  b.threads = so.threads;
  b.progress = so.progress;
  return b;
}

namespace {

using mono_stages::SolverState;  // mono_stages.h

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

// Stops a solve at its next iteration when `interrupted` says so.
class InterruptCallback : public ceres::IterationCallback {
 public:
  explicit InterruptCallback(const std::function<bool()>& interrupted) : interrupted_(interrupted) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return interrupted_ && interrupted_() ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }

 private:
  const std::function<bool()>& interrupted_;
};

struct SolveOutcome {
  int iterations = 0;
  bool converged = true;
  bool handed_over = false;  // SolveByChord: Levenberg-Marquardt finished the solve
  std::string message;
};

// Ceres' solve. `weights` (empty: all 1) multiply each view's squared errors; 0 leaves a
// view out (the bootstrap's counts).
SolveOutcome SolveWithCeres(const std::vector<ViewObservations>& views, const MonoCalibrationOptions& o,
                   const BoardExtent& extent, SolverState* s, const std::vector<int>& weights = {}) {
  ceres::Problem::Options po;
  ceres::Problem problem(po);
  const double aspect = o.fix_aspect_ratio ? o.aspect_ratio : 0.0;
  problem.AddParameterBlock(s->intrinsics.data(), kNumIntrinsics);
  const std::vector<int> constant = ConstantIntrinsicIndices(o);
  if (!constant.empty())
    problem.SetManifold(s->intrinsics.data(), new ceres::SubsetManifold(kNumIntrinsics, constant));
  auto* ordering = new ceres::ParameterBlockOrdering;
  for (size_t v = 0; v < views.size(); ++v) {
    const int w = weights.empty() ? 1 : weights[v];
    if (w == 0) continue;
    auto cost = MakeViewCost(views[v], s->active[v], o.estimate_board_warp, extent, aspect);
    std::vector<double*> blocks = {s->intrinsics.data(), s->poses[v].data()};
    if (o.estimate_board_warp) blocks.push_back(s->warp.data());
    ceres::LossFunction* loss = w == 1 ? nullptr : new ceres::ScaledLoss(nullptr, w, ceres::TAKE_OWNERSHIP);
    problem.AddResidualBlock(cost.release(), loss, blocks);
    ordering->AddElementToGroup(s->poses[v].data(), 0);
  }
  ordering->AddElementToGroup(s->intrinsics.data(), 1);
  if (o.estimate_board_warp) ordering->AddElementToGroup(s->warp.data(), 1);

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.linear_solver_ordering.reset(ordering);
  so.num_threads = o.threads > 0 ? o.threads : DefaultThreadCount();
  so.max_num_iterations = o.max_iterations;
  so.initial_trust_region_radius = o.initial_trust_region_radius;
  so.function_tolerance = o.function_tolerance;
  so.gradient_tolerance = o.gradient_tolerance;
  so.parameter_tolerance = o.parameter_tolerance;
  so.logging_type = ceres::SILENT;
  InterruptCallback interrupt(o.interrupted);
  if (o.interrupted) so.callbacks.push_back(&interrupt);
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (o.interrupted && o.interrupted()) throw Error("interrupted");
  Require(summary.IsSolutionUsable(),
          "the calibration solver failed (" + summary.message +
              "): check the pattern size and that the images show the target");
  return {static_cast<int>(summary.iterations.size()), summary.termination_type == ceres::CONVERGENCE, false,
          summary.message};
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

// Free intrinsics (camera.h indices) under the options.
std::vector<int> FreeIntrinsicIndices(const MonoCalibrationOptions& o) {
  std::vector<int> free_idx;
  const std::vector<int> constant = ConstantIntrinsicIndices(o);
  for (int i = 0; i < kNumIntrinsics; ++i)
    if (std::find(constant.begin(), constant.end(), i) == constant.end()) free_idx.push_back(i);
  return free_idx;
}

// One view linearised at a state: its residuals' Jacobian split into the shared parameters
// (free intrinsics, then the bow) and its pose, as the blocks of the normal equations,
// U = Jp^T Jp, W = Js^T Jp, V = Js^T Js, gp = Jp^T r, gs = Js^T r. The covariance takes
// the Schur complement V - W U^-1 W^T at the optimum; a resample's chord steps
// (SolveByChord) the weighted sum of the same over its views.
struct ViewLinearisation {
  Eigen::Matrix<double, 6, 6> U;
  Eigen::MatrixXd W, V;
  Eigen::Matrix<double, 6, 1> gp;
  Eigen::VectorXd gs;
  double sum_sq = 0;
};

// The shared parameters' layout: free intrinsic indices (camera.h), and whether the bow is
// estimated.
struct SharedColumns {
  std::vector<int> free_idx;
  int nw = 0;
  int size() const { return static_cast<int>(free_idx.size()) + nw; }
};

// Squared error of one view's residuals at a state (pixels^2), or its linearisation.
double ViewSumSq(const ceres::CostFunction& cost, const SolverState& s, size_t v) {
  std::vector<double> r(cost.num_residuals());
  const double* params[3] = {s.intrinsics.data(), s.poses[v].data(), s.warp.data()};
  cost.Evaluate(params, r.data(), nullptr);
  double sq = 0;
  for (double x : r) sq += x * x;
  return sq;
}

// A view's residuals and Jacobians (row-major: intrinsics, pose, bow) at a state, in the
// calling thread's buffers, kept between calls (allocating and zeroing them per view cost
// more than the Jacobian). Valid until the thread's next call; jw only with the bow.
struct ViewJacobians {
  std::vector<double> r, ji, jp, jw;
};

const ViewJacobians& EvaluateView(const ceres::CostFunction& cost, const SolverState& s, size_t v,
                                  const SharedColumns& cols) {
  thread_local ViewJacobians b;
  const int m = cost.num_residuals();
  b.r.resize(m);
  b.ji.resize(m * kNumIntrinsics);
  b.jp.resize(m * 6);
  b.jw.resize(m * 2);
  const double* params[3] = {s.intrinsics.data(), s.poses[v].data(), s.warp.data()};
  double* jac[3] = {b.ji.data(), b.jp.data(), cols.nw ? b.jw.data() : nullptr};
  cost.Evaluate(params, b.r.data(), jac);
  return b;
}

ViewLinearisation Linearise(const ceres::CostFunction& cost, const SolverState& s, size_t v,
                            const SharedColumns& cols) {
  const int m = cost.num_residuals();
  const int nf = static_cast<int>(cols.free_idx.size()), ns = cols.size(), n = ns + 6;
  const ViewJacobians& e = EvaluateView(cost, s, v, cols);
  const std::vector<double>& r = e.r;
  const std::vector<double>& ji = e.ji;
  const std::vector<double>& jp = e.jp;
  const std::vector<double>& jw = e.jw;
  thread_local Eigen::MatrixXd j;
  // One Jacobian, shared columns then pose, column by column; J^T J as dot products of
  // its columns (Eigen's blocked rank update spent ten times the Jacobian's instructions
  // on these 126 x 17 matrices).
  j.resize(m, n);
  for (int row = 0; row < m; ++row) {
    for (int c = 0; c < nf; ++c) j(row, c) = ji[row * kNumIntrinsics + cols.free_idx[c]];
    for (int c = 0; c < cols.nw; ++c) j(row, nf + c) = jw[row * 2 + c];
    for (int c = 0; c < 6; ++c) j(row, ns + c) = jp[row * 6 + c];
  }
  const Eigen::Map<const Eigen::VectorXd> res(r.data(), m);
  ViewLinearisation l;
  l.V.resize(ns, ns);
  l.W.resize(ns, 6);
  l.gs.resize(ns);
  for (int a = 0; a < ns; ++a) {
    for (int b = 0; b <= a; ++b) l.V(a, b) = l.V(b, a) = j.col(a).dot(j.col(b));
    for (int b = 0; b < 6; ++b) l.W(a, b) = j.col(a).dot(j.col(ns + b));
    l.gs[a] = j.col(a).dot(res);
  }
  for (int a = 0; a < 6; ++a) {
    for (int b = 0; b <= a; ++b) l.U(a, b) = l.U(b, a) = j.col(ns + a).dot(j.col(ns + b));
    l.gp[a] = j.col(ns + a).dot(res);
  }
  l.sum_sq = res.squaredNorm();
  return l;
}

// Only the gradient and the squared error of a view at a state (SolveByChord).
struct ViewGradient {
  Eigen::VectorXd gs;
  Eigen::Matrix<double, 6, 1> gp;
  double sum_sq = 0;
};

void UpdateGradient(const ceres::CostFunction& cost, const SolverState& s, size_t v, const SharedColumns& cols,
                    ViewGradient* l) {
  const int m = cost.num_residuals();
  const int nf = static_cast<int>(cols.free_idx.size());
  const ViewJacobians& b = EvaluateView(cost, s, v, cols);
  const std::vector<double>& r = b.r;
  const std::vector<double>& ji = b.ji;
  const std::vector<double>& jp = b.jp;
  const std::vector<double>& jw = b.jw;
  // In local sums (stores through `l` might alias the Jacobians: 3x the instructions).
  double gi[kNumIntrinsics] = {}, gw[2] = {}, gp[6] = {}, sum_sq = 0;
  for (int row = 0; row < m; ++row) {
    const double e = r[row];
    for (int c = 0; c < kNumIntrinsics; ++c) gi[c] += ji[row * kNumIntrinsics + c] * e;
    if (cols.nw)  // else jw is not written
      for (int c = 0; c < 2; ++c) gw[c] += jw[row * 2 + c] * e;
    for (int c = 0; c < 6; ++c) gp[c] += jp[row * 6 + c] * e;
    sum_sq += e * e;
  }
  for (int c = 0; c < nf; ++c) l->gs[c] = gi[cols.free_idx[c]];
  for (int c = 0; c < cols.nw; ++c) l->gs[nf + c] = gw[c];
  for (int c = 0; c < 6; ++c) l->gp[c] = gp[c];
  l->sum_sq = sum_sq;
}

// The views' costs over their points still used (built once: Evaluate is const, so the
// resamples share them across threads).
std::vector<std::unique_ptr<ceres::CostFunction>> ViewCosts(const std::vector<ViewObservations>& views,
                                                            const SolverState& s, const MonoCalibrationOptions& o,
                                                            const BoardExtent& extent) {
  const double aspect = o.fix_aspect_ratio ? o.aspect_ratio : 0.0;
  std::vector<std::unique_ptr<ceres::CostFunction>> costs;
  for (size_t v = 0; v < views.size(); ++v)
    costs.push_back(MakeViewCost(views[v], s.active[v], o.estimate_board_warp, extent, aspect));
  return costs;
}

// Covariance standard deviations from the Schur complement of J^T J on the shared
// parameters (free intrinsics, then the bow).
// `at_optimum`: each view linearised at the optimum (Linearise, SharedColumns of `o`).
void ComputeCovarianceStdDev(const std::vector<ViewObservations>& views,
                             const std::vector<ViewLinearisation>& at_optimum,
                             const MonoCalibrationOptions& o, double sum_sq, int num_residuals,
                             MonoCalibrationResult* result) {
  const std::vector<int> free_idx = FreeIntrinsicIndices(o);
  const int nf = static_cast<int>(free_idx.size());
  const int nw = o.estimate_board_warp ? 2 : 0;
  const int ns = nf + nw;
  Eigen::MatrixXd schur = Eigen::MatrixXd::Zero(ns, ns);
  for (const ViewLinearisation& l : at_optimum) schur += l.V - l.W * l.U.ldlt().solve(l.W.transpose());
  const int num_params = ns + 6 * static_cast<int>(views.size());
  const double sigma2 = sum_sq / std::max(1, num_residuals - num_params);
  std::vector<std::string> names;
  for (int i : free_idx) names.push_back(IntrinsicNames()[i]);
  if (nw) { names.push_back("board_warp_x"); names.push_back("board_warp_y"); }
  const InformationStdDev sd =
      StdDevFromInformation(schur, sigma2, names, o.std_dev_options.max_variance_inflation);
  for (int c = 0; c < nf; ++c) {
    result->std_dev_covariance[free_idx[c]] = sd.std_dev[c];
    result->std_dev_covariance_status[free_idx[c]] = sd.status[c];
  }
  if (o.fix_aspect_ratio && !o.fix_focal_length) {  // fx = aspect * fy
    result->std_dev_covariance[0] = o.aspect_ratio * result->std_dev_covariance[1];
    result->std_dev_covariance_status[0] = result->std_dev_covariance_status[1];
  }
  for (int c = 0; c < nw; ++c) result->board_warp_std_covariance[c] = sd.std_dev[nf + c];
  if (sd.covariance.rows() == ns) {
    result->intrinsics_covariance = Eigen::MatrixXd::Zero(kNumIntrinsics, kNumIntrinsics);
    for (int a = 0; a < nf; ++a)
      for (int b = 0; b < nf; ++b) result->intrinsics_covariance(free_idx[a], free_idx[b]) = sd.covariance(a, b);
  }
  if (!sd.undetermined.empty()) {
    std::string list;
    for (const auto& n : sd.undetermined) list += (list.empty() ? "" : ", ") + n;
    result->warnings.push_back("the views do not determine " + list +
                               ": the model is over-parameterised for these images (hold them fixed, e.g. "
                               "k3 = 0, or take views that tilt the target and fill the image)");
  }
  if (!sd.over_parameterised.empty()) {
    std::string list;
    for (const auto& n : sd.over_parameterised) list += (list.empty() ? "" : "; ") + n;
    result->warnings.push_back("the model is over-parameterised: the views determine only combinations of " +
                               list + "; their values and std devs are large and mean little alone (use the "
                               "default model, or hold some fixed)");
  }
}

// One view's part of the linear model's decrease for a step (ds shared, dp its pose):
// -(2 step' g + step' H step), H = J' J from `blocks` (undamped), g = (gs, gp).
double PredictedDecrease(const ViewLinearisation& blocks, const Eigen::VectorXd& gs,
                         const Eigen::Matrix<double, 6, 1>& gp, const Eigen::VectorXd& ds,
                         const Eigen::Matrix<double, 6, 1>& dp) {
  const double step_g = ds.dot(gs) + dp.dot(gp);
  const double step_h_step = dp.dot(blocks.U * dp) + 2 * ds.dot(blocks.W * dp) + ds.dot(blocks.V * ds);
  return -(2 * step_g + step_h_step);
}

// The parameters of a state, not its corner flags (a trial step's state, without
// reallocating them).
void CopyParameters(const SolverState& from, SolverState* to) {
  to->intrinsics = from.intrinsics;
  to->poses = from.poses;
  to->warp = from.warp;
}

// Levenberg-Marquardt on the reduced normal equations of ViewLinearisation: the poses are
// eliminated view by view, as Ceres' Schur solver does, so a step costs one small dense
// solve on the shared parameters. Views are weighted by `weights` (empty: all 1; 0 leaves a
// view out: the bootstrap's counts). `at_start` (may be null): each view already
// linearised at *s. The damping is Ceres': lambda times the normal equations' diagonal,
// starting at 1 / initial_trust_region_radius and updated by the gain ratio (Nielsen).
// Stops, converged, when a step changes the cost by less than `function_tolerance`
// (relative, as Ceres' function tolerance), or when the linear model predicts less than
// that (at the optimum already). About 4x fewer instructions an iteration than Ceres on
// these small problems; the same optimum (MonoCalibrationTest.OwnSolverReachesCeresOptimum).
SolveOutcome SolveOnNormalEquations(const std::vector<std::unique_ptr<ceres::CostFunction>>& costs,
                                    const SharedColumns& cols, const std::vector<ViewLinearisation>* at_start,
                                    const std::vector<int>& weights, const MonoCalibrationOptions& o,
                                    SolverState* s) {
  const int ns = cols.size(), nf = static_cast<int>(cols.free_idx.size());
  const size_t n = costs.size();
  auto weight = [&weights](size_t v) { return weights.empty() ? 1 : weights[v]; };
  std::vector<ViewLinearisation> lin(n);
  double cost = 0;
  for (size_t v = 0; v < n; ++v) {
    if (weight(v) == 0) continue;
    lin[v] = at_start ? (*at_start)[v] : Linearise(*costs[v], *s, v, cols);
    cost += weight(v) * lin[v].sum_sq;
  }
  Require(std::isfinite(cost), "the calibration solver failed (the starting point's errors are not finite): "
                               "check the pattern size and that the images show the target");
  double lambda = 1.0 / o.initial_trust_region_radius;
  double nu = 2;
  SolveOutcome out;
  out.converged = false;
  std::vector<Eigen::Matrix<double, 6, 6>> u_inv(n);
  std::vector<Eigen::Matrix<double, 6, 1>> dp(n);
  SolverState trial = *s;
  char message[160];
  for (int iteration = 0; iteration < o.max_iterations; ++iteration) {
    if (o.interrupted && o.interrupted()) throw Error("interrupted");
    ++out.iterations;
    // The damped reduced system (S + lambda diag) ds = -b, then each view's pose step.
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(ns, ns);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(ns);
    for (size_t v = 0; v < n; ++v) {
      if (weight(v) == 0) continue;
      const ViewLinearisation& l = lin[v];
      Eigen::Matrix<double, 6, 6> u = l.U;
      Eigen::MatrixXd vv = l.V;
      u.diagonal() *= 1 + lambda;
      vv.diagonal() *= 1 + lambda;
      u_inv[v] = u.inverse();
      const Eigen::MatrixXd wu = l.W * u_inv[v];
      S += weight(v) * (vv - wu * l.W.transpose());
      b += weight(v) * (l.gs - wu * l.gp);
    }
    // Jacobi scaling: the parameters' scales differ by orders of magnitude (fx, k3).
    const Eigen::VectorXd d = S.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
    const Eigen::MatrixXd scaled = d.asDiagonal() * S * d.asDiagonal();
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(scaled);
    const Eigen::VectorXd ds = -(d.asDiagonal() * ldlt.solve(d.asDiagonal() * b));
    bool finite = ldlt.info() == Eigen::Success && ds.allFinite();
    CopyParameters(*s, &trial);
    for (int c = 0; c < nf && finite; ++c) trial.intrinsics[cols.free_idx[c]] += ds[c];
    for (int c = 0; c < cols.nw && finite; ++c) trial.warp[c] += ds[nf + c];
    double predicted = 0, trial_cost = 0;  // the linear model's decrease; the trial's cost
    for (size_t v = 0; v < n && finite; ++v) {
      if (weight(v) == 0) continue;
      const ViewLinearisation& l = lin[v];
      dp[v] = -u_inv[v] * (l.gp + l.W.transpose() * ds);
      predicted += weight(v) * PredictedDecrease(l, l.gs, l.gp, ds, dp[v]);
      for (int k = 0; k < 6; ++k) trial.poses[v][k] += dp[v][k];
      trial_cost += weight(v) * ViewSumSq(*costs[v], trial, v);
    }
    if (!finite || !std::isfinite(trial_cost) || trial_cost >= cost) {
      if (finite && predicted <= o.function_tolerance * cost) {  // nothing left to gain
        std::snprintf(message, sizeof(message), "converged: the model predicts a relative decrease of %.2g < %.2g",
                      predicted / cost, o.function_tolerance);
        out.converged = true;
        out.message = message;
        return out;
      }
      lambda *= nu;
      nu *= 2;
      Require(lambda < 1e16, "the calibration solver failed (no step lowers the cost): check the pattern "
                             "size and that the images show the target");
      continue;
    }
    const double change = (cost - trial_cost) / cost;
    const double rho = predicted > 0 ? (cost - trial_cost) / predicted : 1;
    lambda *= std::max(1.0 / 3, 1 - std::pow(2 * rho - 1, 3));
    nu = 2;
    CopyParameters(trial, s);
    if (change < o.function_tolerance) {
      std::snprintf(message, sizeof(message), "converged: relative cost change %.2g < %.2g", change,
                    o.function_tolerance);
      out.converged = true;
      out.message = message;
      return out;
    }
    cost = 0;
    for (size_t v = 0; v < n; ++v) {
      if (weight(v) == 0) continue;
      lin[v] = Linearise(*costs[v], *s, v, cols);
      cost += weight(v) * lin[v].sum_sq;
    }
  }
  out.message = "stopped after " + std::to_string(o.max_iterations) + " iterations (max_iterations)";
  return out;
}

// Each view's pose eliminated from its blocks at the optimum, once for all resamples:
// U^-1, W U^-1 and the view's Schur term V - W U^-1 W^T.
struct ChordBlocks {
  Eigen::Matrix<double, 6, 6> u_inv;
  Eigen::MatrixXd wu_inv, schur;
};

std::vector<ChordBlocks> ChordBlocksOf(const std::vector<ViewLinearisation>& at_optimum) {
  std::vector<ChordBlocks> blocks(at_optimum.size());
  for (size_t v = 0; v < at_optimum.size(); ++v) {
    const ViewLinearisation& l = at_optimum[v];
    blocks[v].u_inv = l.U.inverse();
    blocks[v].wu_inv = l.W * blocks[v].u_inv;
    blocks[v].schur = l.V - blocks[v].wu_inv * l.W.transpose();
  }
  return blocks;
}

// A bootstrap resample solved by chord (simplified Gauss-Newton) steps from the optimum:
// every step takes the normal equations of the optimum, `at_optimum` (weighted by the
// resample's `weights`), and the exact gradient at the current state. The same optimum
// as Gauss-Newton's (where the gradient is zero), at about its rate from within a few std
// devs of the optimum, where J^T J barely changes; a step then costs a Jacobian and a
// gradient, not the normal equations (three Jacobians' instructions), and the reduced
// system is factored once. The same stopping rules as SolveOnNormalEquations; a step that
// does not lower the cost hands over to it, from where the chord stopped.
SolveOutcome SolveByChord(const std::vector<std::unique_ptr<ceres::CostFunction>>& costs, const SharedColumns& cols,
                          const std::vector<ViewLinearisation>& at_optimum, const std::vector<ChordBlocks>& blocks,
                          const std::vector<int>& weights, const MonoCalibrationOptions& o, SolverState* s) {
  const int ns = cols.size(), nf = static_cast<int>(cols.free_idx.size());
  const size_t n = costs.size();
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(ns, ns);
  double cost = 0;
  std::vector<ViewGradient> lin(n), at_trial(n);  // at the state, at the trial step
  for (size_t v = 0; v < n; ++v) {
    if (weights[v] == 0) continue;
    S += weights[v] * blocks[v].schur;
    lin[v] = {at_optimum[v].gs, at_optimum[v].gp, at_optimum[v].sum_sq};
    at_trial[v].gs.resize(ns);
    cost += weights[v] * lin[v].sum_sq;
  }
  const Eigen::VectorXd d = S.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(d.asDiagonal() * S * d.asDiagonal());
  SolveOutcome out;
  out.converged = false;
  std::vector<Eigen::Matrix<double, 6, 1>> dp(n);
  SolverState trial = *s;
  double previous_change = 0;
  char message[160];
  for (int iteration = 0; iteration < o.max_iterations; ++iteration) {
    if (o.interrupted && o.interrupted()) throw Error("interrupted");
    ++out.iterations;
    Eigen::VectorXd b = Eigen::VectorXd::Zero(ns);
    for (size_t v = 0; v < n; ++v)
      if (weights[v] != 0) b += weights[v] * (lin[v].gs - blocks[v].wu_inv * lin[v].gp);
    const Eigen::VectorXd ds = -(d.asDiagonal() * ldlt.solve(d.asDiagonal() * b));
    bool finite = ldlt.info() == Eigen::Success && ds.allFinite();
    CopyParameters(*s, &trial);
    for (int c = 0; c < nf && finite; ++c) trial.intrinsics[cols.free_idx[c]] += ds[c];
    for (int c = 0; c < cols.nw && finite; ++c) trial.warp[c] += ds[nf + c];
    // The trial's cost and gradient together: a step is nearly always taken.
    double trial_cost = 0;
    for (size_t v = 0; v < n && finite; ++v) {
      if (weights[v] == 0) continue;
      dp[v] = -blocks[v].u_inv * (lin[v].gp + at_optimum[v].W.transpose() * ds);
      for (int k = 0; k < 6; ++k) trial.poses[v][k] += dp[v][k];
      UpdateGradient(*costs[v], trial, v, cols, &at_trial[v]);
      trial_cost += weights[v] * at_trial[v].sum_sq;
    }
    if (!finite || !std::isfinite(trial_cost) || trial_cost >= cost) {
      // The linear model's decrease (as SolveOnNormalEquations'), with the chord's blocks.
      double predicted = 0;
      for (size_t v = 0; v < n && finite; ++v) {
        if (weights[v] == 0) continue;
        predicted += weights[v] * PredictedDecrease(at_optimum[v], lin[v].gs, lin[v].gp, ds, dp[v]);
      }
      if (finite && predicted <= o.function_tolerance * cost) {  // nothing left to gain
        std::snprintf(message, sizeof(message), "converged: the model predicts a relative decrease of %.2g < %.2g",
                      predicted / cost, o.function_tolerance);
        out.converged = true;
        out.message = message;
        return out;
      }
      MonoCalibrationOptions rest_options = o;  // the iterations left
      rest_options.max_iterations = std::max(1, o.max_iterations - out.iterations);
      const SolveOutcome rest = SolveOnNormalEquations(costs, cols, nullptr, weights, rest_options, s);
      out.iterations += rest.iterations;
      out.converged = rest.converged;
      out.handed_over = true;
      out.message = rest.message;
      return out;
    }
    const double change = (cost - trial_cost) / cost;
    CopyParameters(trial, s);
    lin.swap(at_trial);
    cost = trial_cost;
    // Chord steps converge linearly, at a rate the last two changes tell: the decrease still
    // to come is about change * rate / (1 - rate), which must be below the tolerance too
    // (a slow chord, far from the optimum, stopped 1% of a std dev short on its change alone).
    const double rate = previous_change > 0 ? change / previous_change : 0;
    const double to_come = rate < 1 ? change * rate / (1 - rate) : HUGE_VAL;
    previous_change = change;
    if (change < o.function_tolerance && to_come < o.function_tolerance) {
      std::snprintf(message, sizeof(message), "converged: relative cost change %.2g < %.2g", change,
                    o.function_tolerance);
      out.converged = true;
      out.message = message;
      return out;
    }
  }
  out.message = "stopped after " + std::to_string(o.max_iterations) + " iterations (max_iterations)";
  return out;
}

// One solve from *s, by the solver the options name.
SolveOutcome Solve(const std::vector<ViewObservations>& views, const MonoCalibrationOptions& o,
                   const BoardExtent& extent, SolverState* s, const std::vector<int>& weights = {}) {
  if (o.solver == MonoSolverKind::kCeres) return SolveWithCeres(views, o, extent, s, weights);
  const auto costs = ViewCosts(views, *s, o, extent);
  const SharedColumns cols{FreeIntrinsicIndices(o), o.estimate_board_warp ? 2 : 0};
  return SolveOnNormalEquations(costs, cols, nullptr, weights, o, s);
}

// Both standard deviations: the covariance's, and (when asked) the bootstrap's over views,
// each resample re-solved from the optimum with the corners kept as they are.
void ComputeStdDev(const std::vector<ViewObservations>& views, const SolverState& s,
                   const MonoCalibrationOptions& o, const BoardExtent& extent, double sum_sq,
                   int num_residuals, MonoCalibrationResult* result) {
  const StdDevOptions& so = o.std_dev_options;
  for (int i : ConstantIntrinsicIndices(o)) {
    result->std_dev_status[i] = StdDevStatus::kFixed;
    result->std_dev_covariance_status[i] = StdDevStatus::kFixed;
  }
  if (o.fix_aspect_ratio && !o.fix_focal_length) result->std_dev_status[0] = result->std_dev_covariance_status[0] = StdDevStatus::kNotComputed;
  // Every view linearised once at the optimum: the covariance and each resample's first
  // step use the same blocks.
  const auto costs = ViewCosts(views, s, o, extent);
  const SharedColumns cols{FreeIntrinsicIndices(o), o.estimate_board_warp ? 2 : 0};
  std::vector<ViewLinearisation> at_optimum(views.size());
  for (size_t v = 0; v < views.size(); ++v) at_optimum[v] = Linearise(*costs[v], s, v, cols);
  ComputeCovarianceStdDev(views, at_optimum, o, sum_sq, num_residuals, result);
  if (so.method == StdDevMethod::kCovariance) {
    result->std_dev = result->std_dev_covariance;
    result->std_dev_status = result->std_dev_covariance_status;
    result->board_warp_std = result->board_warp_std_covariance;
    result->std_dev_method = "covariance (independent corner noise)";
    return;
  }
  const int n = static_cast<int>(views.size());
  const MonoCalibrationOptions resample = ResampleOptions(o);
  BootstrapSettings settings = BootstrapSettingsOf(so, n);
  settings.interrupted = o.interrupted;
  // Each resample re-solved from the optimum, its views weighted by how often they were
  // drawn; its figures: the intrinsics, then the bow. Each resample's camera and poses are
  // kept too (the projection uncertainty carries them).
  std::vector<BootstrapResample> kept(settings.samples);
  const std::vector<ChordBlocks> chord =
      so.resample_solver == ResampleSolverKind::kCeres ? std::vector<ChordBlocks>() : ChordBlocksOf(at_optimum);
  const BootstrapRun run =
      RunBootstrap(n, settings, [&](size_t draw, const std::vector<int>& counts, std::vector<double>* f) {
        SolverState copy = s;
        const SolveOutcome outcome = so.resample_solver == ResampleSolverKind::kCeres
                                         ? SolveWithCeres(views, resample, extent, &copy, counts)
                                         : SolveByChord(costs, cols, at_optimum, chord, counts, resample, &copy);
        f->assign(copy.intrinsics.begin(), copy.intrinsics.end());
        f->push_back(copy.warp[0]);
        f->push_back(copy.warp[1]);
        BootstrapResample& k = kept[draw];
        k.view_counts = counts;
        k.iterations = outcome.iterations;
        k.handed_over = outcome.handed_over;
        k.intrinsics = copy.intrinsics;
        if (o.fix_aspect_ratio) k.intrinsics[0] = o.aspect_ratio * copy.intrinsics[1];
        for (const auto& p : copy.poses)
          k.T_camera_target.push_back(
              Rigid3::FromAxisAngle(Eigen::Vector3d(p[0], p[1], p[2]), Eigen::Vector3d(p[3], p[4], p[5])));
        return outcome.converged;
      });
  for (size_t draw : run.solved_draws) result->bootstrap_resamples.push_back(std::move(kept[draw]));
  const std::vector<std::vector<double>>& good = run.figures;
  char method[160];
  std::snprintf(method, sizeof(method), "bootstrap over views (%zu resamples of %d views, seed %llu)", good.size(), n,
                static_cast<unsigned long long>(so.seed));
  result->std_dev_method = method;
  if (run.failed > 0)
    result->warnings.push_back(std::to_string(run.failed) + " of " + std::to_string(run.drawn) +
                               " bootstrap resamples failed to solve and were left out");
  if (run.not_converged > 0)
    result->warnings.push_back(std::to_string(run.not_converged) +
                               " bootstrap resamples stopped before converging (max_iterations)");
  if (good.size() < 10) {
    result->warnings.push_back("too few bootstrap resamples solved: no std dev is given");
    result->intrinsics_covariance.resize(0, 0);
    result->bootstrap_resamples.clear();
    return;
  }
  const std::vector<double> sd = ColumnStdDev(good);
  {
    Eigen::MatrixXd x(good.size(), kNumIntrinsics);
    for (size_t b = 0; b < good.size(); ++b)
      for (int i = 0; i < kNumIntrinsics; ++i) x(b, i) = good[b][i];
    const Eigen::MatrixXd centred = x.rowwise() - x.colwise().mean();
    result->intrinsics_covariance = centred.transpose() * centred / static_cast<double>(good.size() - 1);
    for (int i : ConstantIntrinsicIndices(o)) {
      result->intrinsics_covariance.row(i).setZero();
      result->intrinsics_covariance.col(i).setZero();
    }
  }
  for (int i : FreeIntrinsicIndices(o)) {
    if (result->std_dev_covariance_status[i] == StdDevStatus::kUndetermined) {
      result->std_dev_status[i] = StdDevStatus::kUndetermined;
      continue;
    }
    result->std_dev[i] = sd[i];
    result->std_dev_status[i] = StdDevStatus::kEstimated;
  }
  if (o.fix_aspect_ratio && !o.fix_focal_length) {
    result->std_dev[0] = o.aspect_ratio * result->std_dev[1];
    result->std_dev_status[0] = result->std_dev_status[1];
  }
  result->board_warp_std = Eigen::Vector2d(sd[kNumIntrinsics], sd[kNumIntrinsics + 1]);
  std::vector<std::string> names(IntrinsicNames().begin(), IntrinsicNames().end());
  std::vector<bool> compare(kNumIntrinsics);
  for (int i = 0; i < kNumIntrinsics; ++i)
    compare[i] = result->std_dev_status[i] == StdDevStatus::kEstimated &&
                 result->std_dev_covariance_status[i] == StdDevStatus::kEstimated;
  const std::string w = DisagreementWarning(names, std::vector<double>(result->std_dev.begin(), result->std_dev.end()),
                                            std::vector<double>(result->std_dev_covariance.begin(), result->std_dev_covariance.end()),
                                            compare, so.disagreement_factor);
  if (!w.empty()) result->warnings.push_back(w);
}

}  // namespace

namespace mono_stages {

std::vector<std::vector<Eigen::Vector2d>> SolveAndRejectCorners(const std::vector<ViewObservations>& views,
                                                                const MonoCalibrationOptions& o,
                                                                const BoardExtent& extent, SolverState* s,
                                                                MonoCalibrationResult* result) {
  std::vector<std::vector<Eigen::Vector2d>> residuals;
  MonoCalibrationOptions resolve = o;  // after a rejection: from the previous optimum
  resolve.initial_trust_region_radius = o.resolve_trust_region_radius;
  for (int round = 0;; ++round) {
    const SolveOutcome outcome = Solve(views, round == 0 ? o : resolve, extent, s);
    result->iterations += outcome.iterations;
    result->converged = outcome.converged;  // the last solve's is the result's
    result->solver_message = outcome.message;
    ++result->solves;
    residuals = AllResiduals(views, *s, o, extent);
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

}  // namespace mono_stages

namespace {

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
  if (o.compute_std_dev) ComputeStdDev(views, s, o, extent, total_sq, 2 * result.points_used, &result);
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
