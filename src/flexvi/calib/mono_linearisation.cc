// The camera problem linearised for its solvers (mono_solvers.h): each view's cost over its
// points still used, its residuals, and its Jacobian as the blocks of the reduced normal
// equations (the pose apart from the shared parameters). Kept in one place so that the
// normal-equation solver, the chord solver and the covariance use the same blocks; and the
// solvers' one way to say they converged.
#include <algorithm>
#include <cstdio>
#include <memory>

#include "flexvi/calib/mono_solvers.h"
#include "flexvi/calib/reprojection_cost.h"

namespace flexvi::mono_solvers {
namespace {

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

}  // namespace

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

SharedColumns SharedColumnsOf(const MonoCalibrationOptions& o) {
  return {FreeIntrinsicIndices(o), o.estimate_board_warp ? 2 : 0};
}

ViewCostList ViewCosts(const std::vector<ViewObservations>& views, const SolverState& s,
                       const MonoCalibrationOptions& o, const BoardExtent& extent) {
  const double aspect = o.fix_aspect_ratio ? o.aspect_ratio : 0.0;
  ViewCostList costs;
  for (size_t v = 0; v < views.size(); ++v)
    costs.push_back(MakeViewCost(views[v], s.active[v], o.estimate_board_warp, extent, aspect));
  return costs;
}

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

double ViewSumSq(const ceres::CostFunction& cost, const SolverState& s, size_t v) {
  std::vector<double> r(cost.num_residuals());
  const double* params[3] = {s.intrinsics.data(), s.poses[v].data(), s.warp.data()};
  cost.Evaluate(params, r.data(), nullptr);
  double sq = 0;
  for (double x : r) sq += x * x;
  return sq;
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

double PredictedDecrease(const ViewLinearisation& blocks, const Eigen::VectorXd& gs,
                         const Eigen::Matrix<double, 6, 1>& gp, const Eigen::VectorXd& ds,
                         const Eigen::Matrix<double, 6, 1>& dp) {
  const double step_g = ds.dot(gs) + dp.dot(gp);
  const double step_h_step = dp.dot(blocks.U * dp) + 2 * ds.dot(blocks.W * dp) + ds.dot(blocks.V * ds);
  return -(2 * step_g + step_h_step);
}

void CopyParameters(const SolverState& from, SolverState* to) {
  to->intrinsics = from.intrinsics;
  to->poses = from.poses;
  to->warp = from.warp;
}

void MarkConverged(const char* rule, double value, double tolerance, SolveOutcome* out) {
  char message[160];
  std::snprintf(message, sizeof(message), "converged: %s %.2g < %.2g", rule, value, tolerance);
  out->converged = true;
  out->message = message;
}

}  // namespace flexvi::mono_solvers
