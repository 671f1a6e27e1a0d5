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
  // The variances are the runs' sample variances (n - 1 divisor: with 3 runs a divisor of
  // n would be 1.5x off), recomputed here from the runs' F.
  for (const auto* runs : {&e.plain, &e.repeatable}) {
    const auto& variance = runs == &e.plain ? e.F_variance_plain : e.F_variance_repeatable;
    for (int i = 0; i < 9; ++i) {
      double mean = 0, sq = 0;
      for (const auto& s : *runs) mean += s.F[i] / runs->size();
      for (const auto& s : *runs) sq += (s.F[i] - mean) * (s.F[i] - mean);
      EXPECT_NEAR(variance[i], sq / (runs->size() - 1), 1e-9 * sq) << i;
    }
  }
  // Different subsets give different rigs: the plain runs' F varies.
  EXPECT_NE(e.plain[0].F[0], e.plain[1].F[0]);
  // Deterministic for the seed.
  const auto again = CalibrateStereoRepeatable(pairs, left.width(), left.height(), o);
  EXPECT_EQ(again.subset, r.subset);
}

}  // namespace
}  // namespace flexvi
