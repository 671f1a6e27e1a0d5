#include "flexvi/experiments/stereo_repeatability.h"

#include <gtest/gtest.h>

#include <random>

#include "flexvi/synth/render.h"

namespace flexvi {
namespace {

std::vector<StereoPairObservations> SyntheticPairs(const Camera& left, const Camera& right, const Rigid3& rig,
                                                   int count, uint64_t seed, double noise_px = 0.15) {
  const Pattern board = Pattern::Parse("chessboard:9x7:20");
  std::mt19937 rng(static_cast<uint32_t>(seed));
  std::normal_distribution<double> noise(0, noise_px > 0 ? noise_px : 1e-300);
  PoseSamplingOptions po;
  po.min_distance = 600;
  std::vector<StereoPairObservations> pairs;
  const auto poses = RandomTargetPoses(left, board, count, seed, po);
  for (size_t i = 0; i < poses.size(); ++i) {
    StereoPairObservations p{"l" + std::to_string(i), "r" + std::to_string(i), board.Points(), {}, {}};
    for (const auto& x : p.object_points) {
      p.left_points.push_back(left.Project(poses[i] * x) + Eigen::Vector2d(noise(rng), noise(rng)));
      p.right_points.push_back(right.Project(rig * (poses[i] * x)) + Eigen::Vector2d(noise(rng), noise(rng)));
    }
    pairs.push_back(p);
  }
  return pairs;
}

TEST(StereoRepeatabilityTest, RecoversTheRigAndReportsVariances) {
  const Camera left = ExampleCamera(), right = ExampleCamera();
  const Rigid3 rig = Rigid3::FromAxisAngle(Eigen::Vector3d(0.0, -0.06, 0.0), Eigen::Vector3d(-100, 0, 3));
  const auto pairs = SyntheticPairs(left, right, rig, 40, 4);
  RepeatableStereoOptions o;
  o.num_subsets = 10;
  o.subset_size = 12;
  const auto r = CalibrateStereoRepeatable(pairs, left.width(), left.height(), o);
  EXPECT_EQ(r.subset.size(), 12u);
  EXPECT_LT(TranslationDistance(r.stereo.T_right_left, rig), 1.0);
  // The calibrated rig puts exact correspondences on their epipolar lines.
  for (const auto& p : SyntheticPairs(left, right, rig, 3, 99, 0.0))
    EXPECT_LT(EpipolarRms(r.stereo.left, r.stereo.right, r.stereo.T_right_left, p.left_points, p.right_points), 0.1);
  const auto e = StereoRepeatabilityExperiment(pairs, left.width(), left.height(), 3, o);
  ASSERT_EQ(e.repeatable.size(), 3u);
  ASSERT_EQ(e.plain.size(), 3u);
  for (int i = 0; i < 8; ++i) {
    EXPECT_GT(e.F_variance_plain[i], 0.0) << i;
    EXPECT_TRUE(std::isfinite(e.F_variance_repeatable[i])) << i;
  }
  // Deterministic for the seed.
  const auto again = CalibrateStereoRepeatable(pairs, left.width(), left.height(), o);
  EXPECT_EQ(again.subset, r.subset);
}

}  // namespace
}  // namespace flexvi
