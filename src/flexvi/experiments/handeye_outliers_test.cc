#include "flexvi/experiments/handeye_outliers.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "flexvi/synth/handeye_poses.h"

namespace flexvi {
namespace {

// 20 poses, 3 of them off by 1 degree and 8 mm.
SynthHandEyeSet PlantedOutliers() {
  SynthHandEyeOptions so;
  so.num_outliers = 3;
  so.outlier_rotation_deg = 1.0;
  so.outlier_translation = 8.0;
  so.seed = 5;
  return MakeSyntheticHandEye(so);
}

// Planted outlier poses. Var_sum over every pose (the thesis's headline) counts the outlier
// poses whatever X is, so its minimum need not move X towards the truth (measured here: it
// moves it away); pose rejection (the option) drops the movements they spoil, names the
// planted poses, brings X closer to the truth, and places held-out poses better.
TEST(HandEyeOutliersTest, FindsPlantedOutliers) {
  const auto s = PlantedOutliers();
  HandEyeOutlierOptions o;
  o.reject_poses = true;
  const auto r = EliminateHandEyeOutliers(s.poses, o);
  std::printf("X error: all movements %.3f mm, precision %.3f mm, pose rejection %.3f mm\n",
              TranslationDistance(r.X_before, s.T_flange_camera), TranslationDistance(r.X_after, s.T_flange_camera),
              TranslationDistance(r.pose_rejection.X, s.T_flange_camera));
  EXPECT_LT(TranslationDistance(r.pose_rejection.X, s.T_flange_camera),
            0.5 * TranslationDistance(r.X_before, s.T_flange_camera));
  // The headline is Var_sum over every pose with X_after.
  EXPECT_NEAR(r.var_sum_after, VarSum(s.poses, {}, r.X_after), 1e-12 * r.var_sum_after);
  // Movements touching an outlier pose are mostly above the optimal threshold.
  const auto movements = BuildMovements(s.poses.T_base_flange, s.poses.T_camera_target, PairMode::kAll);
  int touching = 0, dropped = 0;
  for (size_t k = 0; k < movements.size(); ++k) {
    const bool bad = std::count(s.outliers.begin(), s.outliers.end(), movements[k].i) ||
                     std::count(s.outliers.begin(), s.outliers.end(), movements[k].j);
    if (!bad) continue;
    ++touching;
    dropped += r.movement_translation[k] >= r.pose_rejection.threshold;
  }
  EXPECT_GT(dropped, 0.8 * touching);
  ASSERT_TRUE(r.pose_rejection.computed);
  for (size_t k = 0; k < r.cross_validation.held_out_msd.size(); ++k)
    std::printf("held-out squared distance, %s: mean %.4f median %.4f mm^2\n",
                r.cross_validation.held_out_msd[k].first.c_str(), r.cross_validation.held_out_msd[k].second,
                r.cross_validation.held_out_median[k].second);
  for (int bad : s.outliers)
    EXPECT_TRUE(std::count(r.pose_rejection.rejected_poses.begin(), r.pose_rejection.rejected_poses.end(), bad))
        << "pose " << bad;
  EXPECT_LE(r.pose_rejection.rejected_poses.size(), s.outliers.size() + 2);
  ASSERT_EQ(r.cross_validation.held_out_msd.size(), 3u);
  EXPECT_EQ(r.cross_validation.held_out_poses, 20);
  // The outlier poses dominate the held-out mean whatever X is; the median shows the rest.
  EXPECT_LT(r.cross_validation.held_out_median[2].second, r.cross_validation.held_out_median[0].second);
  ASSERT_EQ(r.comparison.size(), 5u);
}

// The alternatives are stages that run alone: each returns its own choice, scored by
// Var_sum over every pose with its own X, the same as the experiment's comparison rows. The
// two that start from all movements and accept only improvements are never worse than all
// movements; RANSAC keeps the largest consensus, whatever its Var_sum (here 23.7 against
// 23.3 mm^2 for all movements).
TEST(HandEyeOutliersTest, EachAlternativeRunsAloneAndNeverWorsensVarSum) {
  const auto s = PlantedOutliers();
  HandEyeOutlierOptions o;
  const HandEyeOptions he = OutlierSweepOptions(o);
  EXPECT_EQ(he.pairs, PairMode::kAll);
  EXPECT_EQ(he.bootstrap_samples, 0);
  const auto movements = BuildMovements(s.poses.T_base_flange, s.poses.T_camera_target, PairMode::kAll);
  Rigid3 X_all;
  ASSERT_TRUE(SolveMovementSubset(s.poses, movements, o, &X_all));
  const double all = VarSum(s.poses, he, X_all);
  // One movement is degenerate (a single rotation axis): refused, not thrown.
  Rigid3 unused;
  EXPECT_FALSE(SolveMovementSubset(s.poses, {movements[0]}, o, &unused));
  const HandEyeOutlierResult whole = EliminateHandEyeOutliers(s.poses, o);
  ASSERT_EQ(whole.comparison.size(), 5u);
  int k = 2;
  for (auto method : {EliminateByRobotTranslation, EliminateIteratively, EliminateByRansac}) {
    const AlternativeResult a = method(s.poses, movements, X_all, o);
    std::printf("%s: %d of %zu movements, Var_sum %.4f (all movements %.4f) mm^2\n", a.name.c_str(), a.movements_kept,
                movements.size(), a.var_sum, all);
    if (k < 4) EXPECT_LE(a.var_sum, all * (1 + 1e-12)) << a.name;
    EXPECT_NEAR(a.var_sum, VarSum(s.poses, he, a.X), 1e-9 * all) << a.name;
    EXPECT_GE(a.movements_kept, 3) << a.name;
    EXPECT_LE(a.movements_kept, static_cast<int>(movements.size())) << a.name;
    EXPECT_EQ(whole.comparison[k].name, a.name);
    EXPECT_NEAR(whole.comparison[k].var_sum, a.var_sum, 1e-9 * all) << a.name;
    ++k;
  }
  // RANSAC's inliers are below the median misfit under X_all, measured under a sample's X:
  // the movements that touch the 3 planted poses (54 of 190) are not all among them.
  const AlternativeResult ransac = EliminateByRansac(s.poses, movements, X_all, o);
  EXPECT_LT(ransac.movements_kept, static_cast<int>(movements.size()));
}

PoseSet RealPoses() {
  const std::string path = std::string(FLEXVI_SHARED_DATA) + "/handeye/srm-2013-11-14-1210.json";
  if (!std::filesystem::exists(path)) return {};
  return LoadPoseSet(path);
}

// Inputs that calibrate handeye accepts never abort the sweep: the first 4 real poses, and
// every pose twice (whose duplicate pairs are identity movements: thresholds that keep
// only those are degenerate, skipped and listed).
TEST(HandEyeOutliersRealTest, DegenerateThresholdsAreSkippedNotFatal) {
  const PoseSet all = RealPoses();
  if (all.T_base_flange.empty()) GTEST_SKIP() << "no ../shared/data (hand-eye poses); skipped";
  PoseSet first4 = all, twice = all;
  first4.T_base_flange.resize(4);
  first4.T_camera_target.resize(4);
  twice.T_base_flange.insert(twice.T_base_flange.end(), all.T_base_flange.begin(), all.T_base_flange.end());
  twice.T_camera_target.insert(twice.T_camera_target.end(), all.T_camera_target.begin(), all.T_camera_target.end());
  HandEyeOptions calibrate;
  calibrate.bootstrap_samples = 0;
  for (const PoseSet* p : {&first4, &twice}) {
    ASSERT_NO_THROW(CalibrateHandEye(*p, calibrate));
    HandEyeOutlierOptions o;
    o.reject_poses = true;
    HandEyeOutlierResult r;
    ASSERT_NO_THROW(r = EliminateHandEyeOutliers(*p, o)) << p->T_base_flange.size() << " poses";
    EXPECT_LE(r.var_sum_after, r.var_sum_before);
    int skipped = 0;
    for (const auto& row : r.sweep) {
      if (!row.skipped) continue;
      ++skipped;
      EXPECT_FALSE(row.skip_reason.empty());
    }
    EXPECT_EQ(static_cast<size_t>(skipped), r.notes.size());
    if (p == &twice) EXPECT_GT(skipped, 0);
  }
}

TEST(HandEyeOutliersRealTest, PrecisionOnRealPoses) {
  const PoseSet poses = RealPoses();
  if (poses.T_base_flange.empty()) GTEST_SKIP() << "no ../shared/data (hand-eye poses); skipped";
  HandEyeOutlierOptions o;
  o.reject_poses = true;
  const auto r = EliminateHandEyeOutliers(poses, o);
  std::printf("real: Var_sum over all 17 poses %.4f -> %.4f at threshold %.4f mm (%zu movements kept)\n",
              r.var_sum_before, r.var_sum_after, r.optimal_threshold, r.kept_movements.size());
  std::printf("pose rejection: %.4f over %zu kept poses, %.4f over all, threshold %.4f\n", r.pose_rejection.var_sum_kept,
              17 - r.pose_rejection.rejected_poses.size(), r.pose_rejection.var_sum_all, r.pose_rejection.threshold);
  for (size_t k = 0; k < r.cross_validation.held_out_msd.size(); ++k)
    std::printf("held-out squared distance, %s: mean %.4f median %.4f mm^2\n",
                r.cross_validation.held_out_msd[k].first.c_str(), r.cross_validation.held_out_msd[k].second,
                r.cross_validation.held_out_median[k].second);
  EXPECT_NEAR(r.var_sum_after, VarSum(poses, {}, r.X_after), 1e-12);
  // The peers' Park figure on this file is 0.80 mm^2 (../shared/notes/peer-figures.md).
  EXPECT_LT(r.var_sum_after, 0.80);
  EXPECT_EQ(r.cross_validation.held_out_poses, 17);
}

}  // namespace
}  // namespace flexvi
