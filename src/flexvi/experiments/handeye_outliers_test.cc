#include "flexvi/experiments/handeye_outliers.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "flexvi/synth/handeye_poses.h"

namespace flexvi {
namespace {

// Planted outlier poses: the optimal threshold drops the movements they spoil, the
// precision improves, and X comes closer to the truth.
TEST(HandEyeOutliersTest, FindsPlantedOutliers) {
  SynthHandEyeOptions so;
  so.num_outliers = 3;
  so.outlier_rotation_deg = 1.0;
  so.outlier_translation = 8.0;
  so.seed = 5;
  const auto s = MakeSyntheticHandEye(so);
  const auto r = EliminateHandEyeOutliers(s.poses, {});
  EXPECT_LT(r.var_sum_after, r.var_sum_before);
  EXPECT_LT(TranslationDistance(r.X_after, s.T_flange_camera), TranslationDistance(r.X_before, s.T_flange_camera));
  // Movements touching an outlier pose are mostly above the optimal threshold.
  const auto movements = BuildMovements(s.poses.T_base_flange, s.poses.T_camera_target, PairMode::kAll);
  int touching = 0, dropped = 0;
  for (size_t k = 0; k < movements.size(); ++k) {
    const bool bad = std::count(s.outliers.begin(), s.outliers.end(), movements[k].i) ||
                     std::count(s.outliers.begin(), s.outliers.end(), movements[k].j);
    if (!bad) continue;
    ++touching;
    dropped += r.movement_translation[k] >= r.optimal_threshold;
  }
  EXPECT_GT(dropped, 0.8 * touching);
  for (int bad : s.outliers)
    EXPECT_TRUE(std::count(r.rejected_poses.begin(), r.rejected_poses.end(), bad)) << "pose " << bad;
  // Var_sum over fewer poses is smaller by chance too: a good pose or two may go with them.
  EXPECT_LE(r.rejected_poses.size(), s.outliers.size() + 2);
  ASSERT_EQ(r.comparison.size(), 5u);
}

TEST(HandEyeOutliersRealTest, ImprovesPrecisionOnRealPoses) {
  const std::string path = std::string(FLEXVI_SHARED_DATA) + "/handeye/srm-2013-11-14-1210.json";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no ../shared/data (hand-eye poses); skipped";
  const auto r = EliminateHandEyeOutliers(LoadPoseSet(path), {});
  // Below OpenCV's best method on this file (Park, 0.80 mm^2: ../shared/notes/peer-figures.md),
  // with at most a fifth of the 17 poses rejected.
  EXPECT_LT(r.var_sum_after, 0.78);
  EXPECT_LE(r.rejected_poses.size(), 3u);
  std::printf("real: Var_sum before %.4f after %.4f at threshold %.4f mm\n", r.var_sum_before, r.var_sum_after,
              r.optimal_threshold);
}

}  // namespace
}  // namespace flexvi
