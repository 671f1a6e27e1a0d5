// Hand-eye outlier elimination by precision assessment (the 2014 method): calibrate with
// all movement pairs, measure each movement's misfit dist_i = |t(AX) - t(XB)|, and for each
// threshold d_max of a sweep keep the movements with dist_i < d_max, recalibrate, and
// measure the precision of T_base_target over all poses (the sum of its translation
// variances, Var_sum). The optimal threshold minimises Var_sum. A pose that no kept
// movement involves any more is rejected with its movements and left out of Var_sum (a
// single bad camera pose spoils all of its n - 1 movements; counted in, it would dominate
// Var_sum whatever X is); thresholds that would reject more than max_rejected_poses of the
// poses are skipped, since a Var_sum over few poses is small by chance. Beside it, the classic
// alternatives (Schmidt, Vogt and Niemann 2003, "Robust hand-eye calibration of an
// endoscopic surgery robot using dual quaternions"): dropping movements with large robot
// translations, iterative removal of the worst movement, and RANSAC over movements.
#pragma once

#include <string>
#include <vector>

#include "flexvi/handeye/calibrate_handeye.h"

namespace flexvi {

struct HandEyeOutlierOptions {
  HandEyeOptions handeye;        // setup; movements are all pairs; solver: park (default)
  HandEyeMethod solver = HandEyeMethod::kParkMartin;
  // Threshold sweep: empty = automatic, 40 steps between the 5% and the 100% quantile of
  // dist_i; otherwise from:to:step in the pose unit.
  std::vector<double> thresholds;
  double max_rejected_poses = 0.2;  // fraction of the poses a threshold may reject
  int ransac_iterations = 500;
  uint64_t seed = 1;
  void Check() const;
};

struct ThresholdRow {
  double threshold = 0;
  int movements_kept = 0;
  int poses_kept = 0;
  bool skipped = false;          // fewer than 3 movements or half the poses left
  Eigen::Vector3d variance = Eigen::Vector3d::Zero();
  double var_sum = 0;
};

struct AlternativeResult {
  std::string name;
  int movements_kept = 0;
  Rigid3 X;
  double var_sum = 0;            // on the calibration poses it keeps
  double var_sum_all = 0;        // on all calibration poses
  std::vector<double> var_sum_other;  // on each evaluation pose set
};

struct HandEyeOutlierResult {
  std::vector<double> movement_translation;  // dist_i under the all-pairs X
  std::vector<double> movement_rotation_deg;
  std::vector<ThresholdRow> sweep;
  double optimal_threshold = 0;
  double var_sum_before = 0, var_sum_after = 0;
  Rigid3 X_before, X_after;
  std::vector<int> rejected_poses;            // at the optimal threshold
  std::vector<AlternativeResult> comparison;  // precision (this method) first
  std::vector<std::string> notes;             // skipped thresholds and the like
};

// `evaluation` holds further pose sets of the same rig for out-of-sample Var_sum.
HandEyeOutlierResult EliminateHandEyeOutliers(const PoseSet& poses, const HandEyeOutlierOptions& options,
                                              const std::vector<PoseSet>& evaluation = {});

// Var_sum of T_base_target (eye-to-hand: T_flange_target) over `poses` with this X.
double VarSum(const PoseSet& poses, const HandEyeOptions& options, const Rigid3& X,
              Eigen::Vector3d* variance = nullptr);

}  // namespace flexvi
