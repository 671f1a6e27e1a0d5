#include "flexvi/experiments/handeye_outliers.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "flexvi/core/error.h"

namespace flexvi {

void HandEyeOutlierOptions::Check() const {
  handeye.Check();
  Require(solver != HandEyeMethod::kRefined && solver != HandEyeMethod::kDaniilidis &&
              solver != HandEyeMethod::kShah && solver != HandEyeMethod::kLi,
          "outlier elimination selects movements: use a movement-pair solver (park, tsai, horaud, andreff)");
  Require(ransac_iterations >= 1, "RANSAC needs at least one iteration");
  Require(max_rejected_poses >= 0 && max_rejected_poses < 1, "the rejected pose fraction must be in [0, 1)");
}

double VarSum(const PoseSet& poses, const HandEyeOptions& options, const Rigid3& X, Eigen::Vector3d* variance) {
  HandEyeResult r;
  r.X = X;
  EvaluateHandEye(poses, options, &r);
  if (variance) *variance = r.translation_variance;
  return r.translation_variance_sum;
}

namespace {

std::vector<Rigid3> Robot(const PoseSet& p, HandEyeSetup setup) {
  std::vector<Rigid3> g = p.T_base_flange;
  if (setup == HandEyeSetup::kEyeToHand)
    for (auto& t : g) t = t.Inverse();
  return g;
}

PoseSet Subset(const PoseSet& p, const std::vector<char>& keep) {
  PoseSet out;
  out.unit = p.unit;
  out.source = p.source;
  for (size_t i = 0; i < keep.size(); ++i)
    if (keep[i]) {
      out.T_base_flange.push_back(p.T_base_flange[i]);
      out.T_camera_target.push_back(p.T_camera_target[i]);
    }
  return out;
}

std::vector<double> Misfit(const std::vector<Movement>& mv, const Rigid3& X) {
  std::vector<double> d;
  for (const auto& m : mv) d.push_back(TranslationDistance(m.A * X, X * m.B));
  return d;
}

}  // namespace

HandEyeOutlierResult EliminateHandEyeOutliers(const PoseSet& poses, const HandEyeOutlierOptions& o,
                                              const std::vector<PoseSet>& evaluation) {
  o.Check();
  HandEyeOptions he = o.handeye;
  he.pairs = PairMode::kAll;
  // A normal all-pairs calibration: its checks (pose counts, degenerate motions) and its X.
  HandEyeOptions all_pairs = he;
  all_pairs.method = o.solver;
  const Rigid3 X_all = CalibrateHandEye(poses, all_pairs).X;
  const auto G = Robot(poses, he.setup);
  const auto& V = poses.T_camera_target;
  const auto movements = BuildMovements(G, V, PairMode::kAll);
  auto solve = [&](const std::vector<Movement>& kept) { return SolveHandEye(G, V, kept, o.solver); };
  auto other = [&](const Rigid3& X) {
    std::vector<double> v;
    for (const auto& e : evaluation) v.push_back(VarSum(e, he, X));
    return v;
  };

  HandEyeOutlierResult r;
  r.X_before = X_all;
  r.var_sum_before = VarSum(poses, he, r.X_before);
  r.movement_translation = Misfit(movements, r.X_before);
  for (const auto& m : movements)
    r.movement_rotation_deg.push_back(RotationAngleBetween(m.A * r.X_before, r.X_before * m.B) * 180.0 / M_PI);

  std::vector<double> thresholds = o.thresholds;
  if (thresholds.empty()) {
    std::vector<double> sorted = r.movement_translation;
    std::sort(sorted.begin(), sorted.end());
    const double lo = sorted[static_cast<size_t>(0.05 * (sorted.size() - 1))];
    const double hi = sorted.back() * 1.0001;
    for (int k = 0; k < 40; ++k) thresholds.push_back(lo + (hi - lo) * k / 39.0);
  }
  r.var_sum_after = r.var_sum_before;
  r.X_after = r.X_before;
  r.optimal_threshold = thresholds.back();
  int best_kept = static_cast<int>(movements.size());
  for (double t : thresholds) {
    ThresholdRow row;
    row.threshold = t;
    std::vector<Movement> kept;
    for (size_t i = 0; i < movements.size(); ++i)
      if (r.movement_translation[i] < t) kept.push_back(movements[i]);
    row.movements_kept = static_cast<int>(kept.size());
    if (kept.size() < 3) {
      row.skipped = true;
      char buf[128];
      std::snprintf(buf, sizeof(buf), "threshold %.4g leaves %zu movements (< 3): skipped", t, kept.size());
      r.notes.push_back(buf);
      r.sweep.push_back(row);
      continue;
    }
    std::vector<char> used(G.size(), 0);
    for (const auto& m : kept) used[m.i] = used[m.j] = 1;
    const PoseSet subset = Subset(poses, used);
    row.poses_kept = static_cast<int>(subset.T_base_flange.size());
    if (G.size() - row.poses_kept > o.max_rejected_poses * G.size()) {
      row.skipped = true;
      char buf[128];
      std::snprintf(buf, sizeof(buf), "threshold %.4g rejects %zu of %zu poses: skipped", t,
                    G.size() - row.poses_kept, G.size());
      r.notes.push_back(buf);
      r.sweep.push_back(row);
      continue;
    }
    const Rigid3 X = solve(kept);
    row.var_sum = VarSum(subset, he, X, &row.variance);
    if (row.var_sum < r.var_sum_after) {
      r.var_sum_after = row.var_sum;
      r.X_after = X;
      r.optimal_threshold = t;
      best_kept = row.movements_kept;
      r.rejected_poses.clear();
      for (size_t i = 0; i < used.size(); ++i)
        if (!used[i]) r.rejected_poses.push_back(static_cast<int>(i));
    }
    r.sweep.push_back(row);
  }
  r.comparison.push_back({"precision (dist_i threshold, Var_sum minimum)", best_kept, r.X_after, r.var_sum_after, 0, other(r.X_after)});
  r.comparison.push_back({"none (all movements)", static_cast<int>(movements.size()), r.X_before, r.var_sum_before, 0, other(r.X_before)});

  // Schmidt et al.: drop movements with large robot translations (the same sweep, over
  // the robot's translation instead of the misfit).
  {
    std::vector<double> ta;
    for (const auto& m : movements) ta.push_back(m.A.translation().norm());
    std::vector<double> sorted = ta;
    std::sort(sorted.begin(), sorted.end());
    AlternativeResult best{"robot translation threshold", 0, r.X_before, 1e300, 0, {}};
    for (int k = 0; k < 40; ++k) {
      const double t = sorted[std::min(sorted.size() - 1, static_cast<size_t>((0.1 + 0.9 * k / 39.0) * (sorted.size() - 1)))];
      std::vector<Movement> kept;
      for (size_t i = 0; i < movements.size(); ++i)
        if (ta[i] <= t) kept.push_back(movements[i]);
      if (kept.size() < 3) continue;
      const Rigid3 X = solve(kept);
      const double v = VarSum(poses, he, X);
      if (v < best.var_sum) best = {best.name, static_cast<int>(kept.size()), X, v, 0, {}};
    }
    best.var_sum_other = other(best.X);
    r.comparison.push_back(best);
  }
  // Iterative removal of the worst movement while Var_sum improves.
  {
    std::vector<Movement> kept = movements;
    Rigid3 X = r.X_before;
    double v = r.var_sum_before;
    while (kept.size() > 3) {
      const auto d = Misfit(kept, X);
      const size_t worst = std::max_element(d.begin(), d.end()) - d.begin();
      std::vector<Movement> trial = kept;
      trial.erase(trial.begin() + worst);
      const Rigid3 Xt = solve(trial);
      const double vt = VarSum(poses, he, Xt);
      if (vt >= v) break;
      kept = trial;
      X = Xt;
      v = vt;
    }
    r.comparison.push_back({"iterative removal of the worst movement", static_cast<int>(kept.size()), X, v, 0, other(X)});
  }
  // RANSAC over movements, inliers by the same misfit (below the median of dist_i).
  {
    std::vector<double> sorted = r.movement_translation;
    std::sort(sorted.begin(), sorted.end());
    const double inlier = sorted[sorted.size() / 2];
    std::mt19937_64 rng(o.seed);
    std::vector<Movement> best_inliers;
    for (int it = 0; it < o.ransac_iterations; ++it) {
      std::vector<Movement> sample;
      for (int k = 0; k < 3; ++k) sample.push_back(movements[rng() % movements.size()]);
      Rigid3 X;
      try {
        X = solve(sample);
      } catch (const Error&) {
        continue;  // a degenerate sample
      }
      std::vector<Movement> in;
      const auto d = Misfit(movements, X);
      for (size_t i = 0; i < movements.size(); ++i)
        if (d[i] < inlier) in.push_back(movements[i]);
      if (in.size() > best_inliers.size()) best_inliers = in;
    }
    if (best_inliers.size() < 3) best_inliers = movements;
    const Rigid3 X = solve(best_inliers);
    r.comparison.push_back({"RANSAC over movements", static_cast<int>(best_inliers.size()), X, VarSum(poses, he, X), 0, other(X)});
  }
  for (auto& c : r.comparison) c.var_sum_all = VarSum(poses, he, c.X);
  return r;
}

}  // namespace flexvi
