// The bootstrap resamples' default solver: chord (simplified Gauss-Newton) steps on the
// full data's normal equations, handing over to SolveOnNormalEquations when a step fails
// (mono_solvers.h says why it reaches the same optimum at a third of the cost).
#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "flexvi/calib/mono_solvers.h"
#include "flexvi/core/error.h"

namespace flexvi::mono_solvers {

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

SolveOutcome SolveByChord(const ViewCostList& costs, const SharedColumns& cols,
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
        MarkConverged("the model predicts a relative decrease of", predicted / cost, o.function_tolerance, &out);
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
      MarkConverged("relative cost change", change, o.function_tolerance, &out);
      return out;
    }
  }
  out.message = "stopped after " + std::to_string(o.max_iterations) + " iterations (max_iterations)";
  return out;
}

}  // namespace flexvi::mono_solvers
