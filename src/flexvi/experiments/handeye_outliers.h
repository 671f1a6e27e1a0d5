// Hand-eye outlier elimination by precision assessment (the 2014 method): calibrate with
// all movement pairs, measure each movement's misfit dist_i = |t(AX) - t(XB)|, and for each
// threshold d_max of a sweep keep the movements with dist_i < d_max, recalibrate, and
// measure the precision of T_base_target = G_i X V_i over every pose (the sum of its
// translation variances, Var_sum, as the thesis defines it). The optimal threshold
// minimises that Var_sum; it is the headline. A threshold whose kept movements are
// degenerate (too few, parallel rotation axes) is skipped and listed, never fatal.
//
// Pose rejection (an option, reported apart): a pose that no kept movement involves any
// more is dropped and left out of Var_sum, which is then over fewer poses and smaller by
// chance; so it comes with out-of-sample evidence: k-fold cross-validation over the poses,
// each fold's held-out poses scored by how far their T_base_target = G X V lies from the
// mean of the training poses' (mean squared distance), for no elimination, the thesis's
// elimination and pose rejection alike.
//
// Beside it, the classic alternatives (Schmidt, Vogt and Niemann 2003, "Robust hand-eye
// calibration of an endoscopic surgery robot using dual quaternions"): dropping movements
// with large robot translations, iterative removal of the worst movement, and RANSAC over
// movements; all scored by Var_sum over every pose.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "flexvi/core/progress.h"
#include "flexvi/handeye/calibrate_handeye.h"

namespace flexvi {

struct HandEyeOutlierOptions {
  HandEyeOptions handeye;        // setup; movements are all pairs
  HandEyeMethod solver = HandEyeMethod::kParkMartin;  // a movement solver
  // Threshold sweep: empty = automatic, 40 steps between the 5% and the 100% quantile of
  // dist_i; otherwise from:to:step in the pose unit.
  std::vector<double> thresholds;
  bool reject_poses = false;        // also run pose rejection, with its cross-validation
  double max_rejected_poses = 0.2;  // fraction of the poses pose rejection may drop
  int folds = 5;                    // of the cross-validation (at most the number of poses)
  int ransac_iterations = 500;
  uint64_t seed = 1;
  // Called as the work advances: (stage, done, total); may be empty.
  ProgressFn progress;
  void Check() const;
};

struct ThresholdRow {
  double threshold = 0;
  int movements_kept = 0;
  int poses_kept = 0;            // poses that some kept movement involves
  bool skipped = false;
  std::string skip_reason;       // why skipped (degenerate kept movements, ...)
  Eigen::Vector3d variance = Eigen::Vector3d::Zero();  // over every pose
  double var_sum = 0;            // over every pose (the thesis's Var_sum)
  double var_sum_kept = 0;       // over the poses kept (pose rejection's measure)
};

struct AlternativeResult {
  std::string name;
  int movements_kept = 0;
  Rigid3 X;
  double var_sum = 0;                 // over every calibration pose
  std::vector<double> var_sum_other;  // over each evaluation pose set
};

struct PoseRejectionResult {
  bool computed = false;
  double threshold = 0;
  int movements_kept = 0;
  Rigid3 X;
  std::vector<int> rejected_poses;
  double var_sum_kept = 0;   // over the poses kept
  double var_sum_all = 0;    // over every pose
  std::vector<double> var_sum_other;
};

struct CrossValidationResult {
  int folds = 0;
  int held_out_poses = 0;
  // Mean squared distance (pose unit^2) of held-out poses' T_base_target from the training
  // poses' mean, per method; "none", "precision" and (with pose rejection) "pose rejection".
  std::vector<std::pair<std::string, double>> held_out_msd;
  // The median of those squared distances: what a typical held-out pose shows, which a few
  // outlier poses (far off whatever X is) do not dominate.
  std::vector<std::pair<std::string, double>> held_out_median;
  std::vector<std::string> notes;  // folds that could not be solved
};

struct HandEyeOutlierResult {
  std::vector<double> movement_translation;  // dist_i under the all-pairs X
  std::vector<double> movement_rotation_deg;
  std::vector<std::pair<int, int>> movement_pairs;  // (i, j) of each movement
  std::vector<ThresholdRow> sweep;
  double optimal_threshold = 0;
  double var_sum_before = 0, var_sum_after = 0;  // over every pose
  Rigid3 X_before, X_after;
  std::vector<int> kept_movements;             // indices into movement_pairs, at the optimum
  std::vector<int> poses_without_movements;    // at the optimum (still counted in Var_sum)
  PoseRejectionResult pose_rejection;
  CrossValidationResult cross_validation;
  std::vector<AlternativeResult> comparison;  // precision (this method) first
  std::vector<std::string> notes;             // skipped thresholds and the like
};

// Every threshold and each alternative solves over all n (n - 1) / 2 movements (and the
// iterative removal up to that many times): the experiment takes at most this many poses
// (measured in docs/bad-input.md: 300 poses take about N s).
constexpr size_t kMaxOutlierExperimentPoses = 300;

// `evaluation` holds further pose sets of the same rig for out-of-sample Var_sum.
HandEyeOutlierResult EliminateHandEyeOutliers(const PoseSet& poses, const HandEyeOutlierOptions& options,
                                              const std::vector<PoseSet>& evaluation = {});

// The stages, each callable alone. The hand-eye options every stage solves with: the
// user's, over all movement pairs, without bootstrap or the other-setup check.
HandEyeOptions OutlierSweepOptions(const HandEyeOutlierOptions& options);
// X from a subset of the movements with the options' movement solver; false (X untouched
// or not finite) when the subset is degenerate or the solver fails.
bool SolveMovementSubset(const PoseSet& poses, const std::vector<Movement>& kept,
                         const HandEyeOutlierOptions& options, Rigid3* X);
// The classic alternatives over the all-pairs `movements` (BuildMovements, PairMode::kAll)
// and their X (`X_all`), each scored by Var_sum over every pose (var_sum_other left
// empty): drop movements whose robot translation exceeds a threshold (40 quantiles from
// the 10%, the best kept); remove the worst movement (largest misfit) while Var_sum
// improves; RANSAC over samples of 3 movements, inliers below the median misfit under
// X_all, the largest inlier set re-solved (options.seed, options.ransac_iterations).
AlternativeResult EliminateByRobotTranslation(const PoseSet& poses, const std::vector<Movement>& movements,
                                              const Rigid3& X_all, const HandEyeOutlierOptions& options);
AlternativeResult EliminateIteratively(const PoseSet& poses, const std::vector<Movement>& movements,
                                       const Rigid3& X_all, const HandEyeOutlierOptions& options);
AlternativeResult EliminateByRansac(const PoseSet& poses, const std::vector<Movement>& movements,
                                    const Rigid3& X_all, const HandEyeOutlierOptions& options);

// Var_sum of T_base_target (eye-to-hand: T_flange_target) over `poses` with this X.
double VarSum(const PoseSet& poses, const HandEyeOptions& options, const Rigid3& X,
              Eigen::Vector3d* variance = nullptr);

}  // namespace flexvi
