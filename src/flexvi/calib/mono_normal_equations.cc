// The camera problem's default solver: Levenberg-Marquardt on the reduced normal equations
// (mono_solvers.h says how and why), in its own file so that the damping and stopping
// rules can be read, and compared with the chord solver's, without the rest.
#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "flexvi/calib/mono_solvers.h"
#include "flexvi/core/error.h"

namespace flexvi::mono_solvers {

SolveOutcome SolveOnNormalEquations(const ViewCostList& costs,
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
        MarkConverged("the model predicts a relative decrease of", predicted / cost, o.function_tolerance, &out);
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
      MarkConverged("relative cost change", change, o.function_tolerance, &out);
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

}  // namespace flexvi::mono_solvers
