#include "flexvi/experiments/handeye_outliers.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "flexvi/core/error.h"

namespace flexvi {

void HandEyeOutlierOptions::Check() const {
  handeye.Check();
  Require(IsMovementMethod(solver),
          "outlier elimination selects movements: use a movement-pair solver (park, tsai, horaud, andreff, daniilidis)");
  Require(ransac_iterations >= 1, "RANSAC needs at least one iteration");
  Require(max_rejected_poses >= 0 && max_rejected_poses < 1, "the rejected pose fraction must be in [0, 1)");
  Require(folds >= 2, "cross-validation needs at least 2 folds");
}

double VarSum(const PoseSet& poses, const HandEyeOptions& options, const Rigid3& X, Eigen::Vector3d* variance) {
  HandEyeResult r;
  r.X = X;
  EvaluateHandEye(poses, options, &r);
  if (variance) *variance = r.translation_variance;
  return r.translation_variance_sum;
}

namespace {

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

std::string Printf(const char* fmt, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), fmt, a, b, c);
  return buf;
}

// The sweep on one pose set: both optima (thesis, and pose rejection when asked).
struct Sweep {
  Rigid3 X_all;
  std::vector<Movement> movements;
  std::vector<double> misfit;
  std::vector<ThresholdRow> rows;
  std::vector<std::string> notes;
  double var_sum_all = 0;
  double threshold = 0, var_sum = 0;
  Rigid3 X;
  std::vector<int> kept;
  PoseRejectionResult rejection;
};

// `stage` names the sweep in progress reports.
Sweep RunSweep(const PoseSet& poses, const HandEyeOutlierOptions& o, const HandEyeOptions& he,
               const std::string& stage) {
  Sweep s;
  const auto G = RobotPoses(poses, he.setup);
  const auto& V = poses.T_camera_target;
  s.movements = BuildMovements(G, V, PairMode::kAll);
  const std::string degenerate = MotionDegeneracy(s.movements, he);
  Require(degenerate.empty() || he.allow_degenerate, "degenerate motions: " + degenerate);
  s.X_all = SolveHandEye(G, V, s.movements, o.solver, he.solver);
  s.var_sum_all = VarSum(poses, he, s.X_all);
  s.misfit = Misfit(s.movements, s.X_all);
  std::vector<double> thresholds = o.thresholds;
  if (thresholds.empty()) {
    std::vector<double> sorted = s.misfit;
    std::sort(sorted.begin(), sorted.end());
    const double lo = sorted[static_cast<size_t>(0.05 * (sorted.size() - 1))];
    const double hi = sorted.back() * 1.0001 + 1e-300;
    for (int k = 0; k < 40; ++k) thresholds.push_back(lo + (hi - lo) * k / 39.0);
  }
  s.X = s.X_all;
  s.var_sum = s.var_sum_all;
  s.threshold = thresholds.back();
  for (size_t i = 0; i < s.movements.size(); ++i) s.kept.push_back(static_cast<int>(i));
  s.rejection.computed = o.reject_poses;
  s.rejection.X = s.X_all;
  s.rejection.var_sum_kept = s.var_sum_all;
  s.rejection.threshold = thresholds.back();
  s.rejection.movements_kept = static_cast<int>(s.movements.size());
  for (size_t k = 0; k < thresholds.size(); ++k) {
    const double t = thresholds[k];
    if (o.progress) o.progress(stage, k + 1, thresholds.size());
    ThresholdRow row;
    row.threshold = t;
    std::vector<Movement> kept;
    std::vector<int> kept_idx;
    for (size_t i = 0; i < s.movements.size(); ++i)
      if (s.misfit[i] < t) {
        kept.push_back(s.movements[i]);
        kept_idx.push_back(static_cast<int>(i));
      }
    row.movements_kept = static_cast<int>(kept.size());
    std::vector<char> used(G.size(), 0);
    for (const auto& m : kept) used[m.i] = used[m.j] = 1;
    row.poses_kept = static_cast<int>(std::count(used.begin(), used.end(), 1));
    row.skip_reason = MotionDegeneracy(kept, he);
    Rigid3 X;
    if (row.skip_reason.empty()) {
      try {
        X = SolveHandEye(G, V, kept, o.solver, he.solver);
        if (!X.Matrix().allFinite()) row.skip_reason = "no finite solution";
      } catch (const Error& e) {
        row.skip_reason = e.what();
      }
    }
    if (!row.skip_reason.empty()) {
      row.skipped = true;
      s.notes.push_back(Printf("threshold %.4g: skipped, ", t) + std::to_string(kept.size()) +
                        " movements kept: " + row.skip_reason);
      s.rows.push_back(row);
      continue;
    }
    row.var_sum = VarSum(poses, he, X, &row.variance);
    row.var_sum_kept = row.poses_kept >= 2 ? VarSum(Subset(poses, used), he, X) : 0;
    if (row.var_sum < s.var_sum) {
      s.var_sum = row.var_sum;
      s.X = X;
      s.threshold = t;
      s.kept = kept_idx;
    }
    const bool rejection_allowed = G.size() - row.poses_kept <= o.max_rejected_poses * G.size() && row.poses_kept >= 3;
    if (o.reject_poses && rejection_allowed && row.var_sum_kept < s.rejection.var_sum_kept) {
      s.rejection.var_sum_kept = row.var_sum_kept;
      s.rejection.X = X;
      s.rejection.threshold = t;
      s.rejection.movements_kept = row.movements_kept;
      s.rejection.rejected_poses.clear();
      for (size_t i = 0; i < used.size(); ++i)
        if (!used[i]) s.rejection.rejected_poses.push_back(static_cast<int>(i));
    }
    s.rows.push_back(row);
  }
  s.rejection.var_sum_all = VarSum(poses, he, s.rejection.X);
  return s;
}

// Held-out poses' T_base_target against the training poses' mean: squared distances.
std::vector<double> HeldOutSquares(const PoseSet& train, const std::vector<int>& train_rejected, const PoseSet& held,
                      const HandEyeOptions& he, const Rigid3& X) {
  const auto G = RobotPoses(train, he.setup), Gh = RobotPoses(held, he.setup);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  int n = 0;
  for (size_t i = 0; i < G.size(); ++i) {
    if (std::count(train_rejected.begin(), train_rejected.end(), static_cast<int>(i))) continue;
    mean += (G[i] * X * train.T_camera_target[i]).translation();
    ++n;
  }
  mean /= std::max(1, n);
  std::vector<double> sq;
  for (size_t h = 0; h < Gh.size(); ++h) sq.push_back(((Gh[h] * X * held.T_camera_target[h]).translation() - mean).squaredNorm());
  return sq;
}

CrossValidationResult CrossValidate(const PoseSet& poses, const HandEyeOutlierOptions& o, const HandEyeOptions& he) {
  CrossValidationResult cv;
  const int n = static_cast<int>(poses.T_base_flange.size());
  cv.folds = std::min(o.folds, n);
  std::vector<double> none, precision, rejection;
  auto append = [](std::vector<double>* to, const std::vector<double>& from) { to->insert(to->end(), from.begin(), from.end()); };
  for (int f = 0; f < cv.folds; ++f) {
    std::vector<char> train(n), held(n);
    for (int i = 0; i < n; ++i) (i % cv.folds == f ? held : train)[i] = 1;
    const PoseSet tr = Subset(poses, train), ho = Subset(poses, held);
    try {
      Require(tr.T_base_flange.size() >= 3, "fewer than 3 training poses");
      const Sweep s = RunSweep(tr, o, he, "cross-validation fold " + std::to_string(f + 1) + " of " +
                                               std::to_string(cv.folds) + ": threshold sweep");
      append(&none, HeldOutSquares(tr, {}, ho, he, s.X_all));
      append(&precision, HeldOutSquares(tr, {}, ho, he, s.X));
      append(&rejection, HeldOutSquares(tr, s.rejection.rejected_poses, ho, he, s.rejection.X));
      cv.held_out_poses += static_cast<int>(ho.T_base_flange.size());
    } catch (const Error& e) {
      cv.notes.push_back("fold " + std::to_string(f + 1) + " of " + std::to_string(cv.folds) + " skipped: " + e.what());
    }
  }
  if (cv.held_out_poses == 0) return cv;
  auto add = [&](const std::string& name, std::vector<double> sq) {
    double sum = 0;
    for (double v : sq) sum += v;
    cv.held_out_msd.push_back({name, sum / sq.size()});
    std::sort(sq.begin(), sq.end());
    const size_t m = sq.size() / 2;
    cv.held_out_median.push_back({name, sq.size() % 2 ? sq[m] : 0.5 * (sq[m - 1] + sq[m])});
  };
  add("none (all movements)", none);
  add("precision (thesis: Var_sum over every pose)", precision);
  if (o.reject_poses) add("pose rejection (Var_sum over kept poses)", rejection);
  return cv;
}

}  // namespace

HandEyeOptions OutlierSweepOptions(const HandEyeOutlierOptions& o) {
  HandEyeOptions he = o.handeye;
  he.pairs = PairMode::kAll;
  he.bootstrap_samples = 0;
  he.check_other_setup = false;
  return he;
}

bool SolveMovementSubset(const PoseSet& poses, const std::vector<Movement>& kept, const HandEyeOutlierOptions& o,
                         Rigid3* X) {
  const HandEyeOptions he = OutlierSweepOptions(o);
  if (!MotionDegeneracy(kept, he).empty()) return false;
  try {
    *X = SolveHandEye(RobotPoses(poses, he.setup), poses.T_camera_target, kept, o.solver, he.solver);
  } catch (const Error&) {
    return false;
  }
  return X->Matrix().allFinite();
}

AlternativeResult EliminateByRobotTranslation(const PoseSet& poses, const std::vector<Movement>& movements,
                                              const Rigid3& X_all, const HandEyeOutlierOptions& o) {
  const HandEyeOptions he = OutlierSweepOptions(o);
  std::vector<double> ta;
  for (const auto& m : movements) ta.push_back(m.A.translation().norm());
  std::vector<double> sorted = ta;
  std::sort(sorted.begin(), sorted.end());
  AlternativeResult best{"robot translation threshold", static_cast<int>(movements.size()), X_all,
                         VarSum(poses, he, X_all), {}};
  for (int k = 0; k < 40; ++k) {
    if (o.progress) o.progress("robot translation sweep", k + 1, 40);
    const double t = sorted[std::min(sorted.size() - 1, static_cast<size_t>((0.1 + 0.9 * k / 39.0) * (sorted.size() - 1)))];
    std::vector<Movement> kept;
    for (size_t i = 0; i < movements.size(); ++i)
      if (ta[i] <= t) kept.push_back(movements[i]);
    Rigid3 X;
    if (!SolveMovementSubset(poses, kept, o, &X)) continue;
    const double v = VarSum(poses, he, X);
    if (v < best.var_sum) best = {best.name, static_cast<int>(kept.size()), X, v, {}};
  }
  return best;
}

AlternativeResult EliminateIteratively(const PoseSet& poses, const std::vector<Movement>& movements,
                                       const Rigid3& X_all, const HandEyeOutlierOptions& o) {
  const HandEyeOptions he = OutlierSweepOptions(o);
  std::vector<Movement> kept = movements;
  Rigid3 X = X_all;
  double v = VarSum(poses, he, X_all);
  while (kept.size() > 3) {
    if (o.progress) o.progress("iterative removal", movements.size() - kept.size() + 1, movements.size() - 3);
    const auto d = Misfit(kept, X);
    const size_t worst = std::max_element(d.begin(), d.end()) - d.begin();
    std::vector<Movement> trial = kept;
    trial.erase(trial.begin() + worst);
    Rigid3 Xt;
    if (!SolveMovementSubset(poses, trial, o, &Xt)) break;
    const double vt = VarSum(poses, he, Xt);
    if (vt >= v) break;
    kept = trial;
    X = Xt;
    v = vt;
  }
  return {"iterative removal of the worst movement", static_cast<int>(kept.size()), X, v, {}};
}

AlternativeResult EliminateByRansac(const PoseSet& poses, const std::vector<Movement>& movements,
                                    const Rigid3& X_all, const HandEyeOutlierOptions& o) {
  const HandEyeOptions he = OutlierSweepOptions(o);
  std::vector<double> sorted = Misfit(movements, X_all);
  std::sort(sorted.begin(), sorted.end());
  const double inlier = sorted[sorted.size() / 2];
  std::mt19937_64 rng(o.seed);
  std::vector<Movement> best_inliers;
  for (int it = 0; it < o.ransac_iterations; ++it) {
    if (o.progress) o.progress("RANSAC", it + 1, o.ransac_iterations);
    std::vector<Movement> sample;
    for (int k = 0; k < 3; ++k) sample.push_back(movements[rng() % movements.size()]);
    Rigid3 X;
    if (!SolveMovementSubset(poses, sample, o, &X)) continue;  // a degenerate sample
    std::vector<Movement> in;
    const auto d = Misfit(movements, X);
    for (size_t i = 0; i < movements.size(); ++i)
      if (d[i] < inlier) in.push_back(movements[i]);
    if (in.size() > best_inliers.size()) best_inliers = in;
  }
  Rigid3 X = X_all;
  if (!SolveMovementSubset(poses, best_inliers, o, &X)) {
    best_inliers = movements;
    X = X_all;
  }
  return {"RANSAC over movements", static_cast<int>(best_inliers.size()), X, VarSum(poses, he, X), {}};
}

HandEyeOutlierResult EliminateHandEyeOutliers(const PoseSet& poses, const HandEyeOutlierOptions& o,
                                              const std::vector<PoseSet>& evaluation) {
  o.Check();
  Require(poses.T_base_flange.size() <= kMaxOutlierExperimentPoses,
          "the outlier experiment takes at most " + std::to_string(kMaxOutlierExperimentPoses) + " poses (" +
              std::to_string(poses.T_base_flange.size()) +
              " given; its work grows as the square of the movements): give a subset of the poses");
  const HandEyeOptions he = OutlierSweepOptions(o);
  // A normal all-pairs calibration's checks (pose counts, degenerate motions).
  HandEyeOptions check = he;
  check.method = o.solver;
  CalibrateHandEye(poses, check);
  auto other = [&](const Rigid3& X) {
    std::vector<double> v;
    for (const auto& e : evaluation) v.push_back(VarSum(e, he, X));
    return v;
  };

  const Sweep s = RunSweep(poses, o, he, "threshold sweep");
  const auto& movements = s.movements;
  HandEyeOutlierResult r;
  r.X_before = s.X_all;
  r.var_sum_before = s.var_sum_all;
  r.movement_translation = s.misfit;
  for (const auto& m : movements) {
    r.movement_rotation_deg.push_back(RotationAngleBetween(m.A * r.X_before, r.X_before * m.B) * 180.0 / M_PI);
    r.movement_pairs.push_back({m.i, m.j});
  }
  r.sweep = s.rows;
  r.notes = s.notes;
  r.optimal_threshold = s.threshold;
  r.X_after = s.X;
  r.var_sum_after = s.var_sum;
  r.kept_movements = s.kept;
  std::vector<char> used(poses.T_base_flange.size(), 0);
  for (int k : s.kept) used[movements[k].i] = used[movements[k].j] = 1;
  for (size_t i = 0; i < used.size(); ++i)
    if (!used[i]) r.poses_without_movements.push_back(static_cast<int>(i));
  if (o.reject_poses) {
    r.pose_rejection = s.rejection;
    r.pose_rejection.var_sum_other = other(s.rejection.X);
  }
  r.cross_validation = CrossValidate(poses, o, he);

  r.comparison.push_back({"precision (dist_i threshold, Var_sum over every pose)", static_cast<int>(s.kept.size()),
                          r.X_after, r.var_sum_after, other(r.X_after)});
  r.comparison.push_back({"none (all movements)", static_cast<int>(movements.size()), r.X_before, r.var_sum_before,
                          other(r.X_before)});
  for (auto method : {EliminateByRobotTranslation, EliminateIteratively, EliminateByRansac}) {
    AlternativeResult alternative = method(poses, movements, r.X_before, o);
    alternative.var_sum_other = other(alternative.X);
    r.comparison.push_back(alternative);
  }
  return r;
}

}  // namespace flexvi
