#include "flexvi/experiments/stereo_repeatability.h"

#include <gtest/gtest.h>

#include <cmath>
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

// Partial views of an id board (ChArUco): each pair holds only the corners both cameras
// saw (by id), as DetectStereoPairs gives them, and most pairs hold part of the board. The
// method must still recover the rig and both cameras against the synthetic truth.
TEST(StereoRepeatabilityTest, PartialViewsOfAnIdBoardRecoverTheRig) {
  const Pattern board = Pattern::Parse("charuco:11x8:20:15:DICT_5X5_100");
  const Camera left = ExampleCamera(), right = ExampleCamera();
  const Rigid3 rig = Rigid3::FromAxisAngle(Eigen::Vector3d(0.0, -0.06, 0.0), Eigen::Vector3d(-100, 0, 3));
  PoseSamplingOptions po;
  po.min_distance = 500;
  po.max_distance = 800;
  po.min_visible_fraction = 0.4;
  const auto poses = RandomTargetPoses(left, board, 60, 8, po);
  std::mt19937 rng(8);
  std::normal_distribution<double> noise(0, 0.15);
  const double margin = 15;
  auto inside = [&](const Camera& c, const Eigen::Vector3d& p, Eigen::Vector2d* px) {
    if (p.z() <= 0) return false;
    *px = c.Project(p);
    return px->x() >= margin && px->y() >= margin && px->x() <= c.width() - 1 - margin &&
           px->y() <= c.height() - 1 - margin;
  };
  const auto points = board.Points();
  std::vector<StereoPairObservations> pairs;
  int partial = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    StereoPairObservations p{"l" + std::to_string(i), "r" + std::to_string(i), {}, {}, {}};
    for (const auto& x : points) {
      Eigen::Vector2d pl, pr;
      if (!inside(left, poses[i] * x, &pl) || !inside(right, rig * (poses[i] * x), &pr)) continue;
      p.object_points.push_back(x);
      p.left_points.push_back(pl + Eigen::Vector2d(noise(rng), noise(rng)));
      p.right_points.push_back(pr + Eigen::Vector2d(noise(rng), noise(rng)));
    }
    if (p.object_points.size() < 8) continue;  // --min-corners' default
    partial += p.object_points.size() < points.size();
    pairs.push_back(p);
  }
  ASSERT_GE(pairs.size(), 30u);
  EXPECT_GT(partial, static_cast<int>(pairs.size()) / 2) << "the test needs mostly partial pairs";
  RepeatableStereoOptions o;
  o.num_subsets = 10;
  o.subset_size = 20;
  const auto r = CalibrateStereoRepeatable(pairs, left.width(), left.height(), o);
  ASSERT_EQ(r.subset.size(), 20u);
  // Each camera within 4 of its own std devs of the truth: the covariance's, on the
  // chosen subset's views of that camera (independent synthetic noise: the covariance is
  // exact there, MonoCalibrationTest.StdDevMatchesMonteCarloSpread).
  double cx_variance = 0;  // of the two principal points' x, px^2
  for (int side = 0; side < 2; ++side) {
    std::vector<ViewObservations> views;
    for (int k : r.subset)
      views.push_back({side ? pairs[k].right_file : pairs[k].left_file, pairs[k].object_points,
                       side ? pairs[k].right_points : pairs[k].left_points});
    MonoCalibrationOptions mo;
    mo.std_dev_options.method = StdDevMethod::kCovariance;
    const auto m = CalibrateCamera(views, left.width(), left.height(), mo);
    const Camera& c = side ? r.stereo.right : r.stereo.left;
    for (int i : {0, 1, 2, 3}) {
      ASSERT_EQ(m.std_dev_status[i], StdDevStatus::kEstimated);
      EXPECT_NEAR(c.params()[i], m.camera.params()[i], 1e-6 * left.fx()) << "the method's camera is this calibration";
      EXPECT_LT(std::abs(c.params()[i] - left.params()[i]), 4 * m.std_dev[i]) << side << " " << IntrinsicNames()[i];
    }
    cx_variance += m.std_dev[2] * m.std_dev[2];
  }
  // With the cameras held, the rig's rotation takes up their principal points' errors
  // (about (dcx_right - dcx_left) / f about y): within 4 of that std dev; T within 2% of
  // the 100 mm baseline.
  EXPECT_LT(RotationAngleBetween(r.stereo.T_right_left, rig), 4 * std::sqrt(cx_variance) / left.fx());
  EXPECT_LT(TranslationDistance(r.stereo.T_right_left, rig), 2.0);
  // Exact correspondences of the whole board lie on the calibrated rig's epipolar lines.
  const Rigid3 check = Rigid3::FromAxisAngle(Eigen::Vector3d(0.2, -0.1, 0.05), Eigen::Vector3d(-100, -70, 700));
  std::vector<Eigen::Vector2d> pl, pr;
  for (const auto& x : points) {
    Eigen::Vector2d a, b;
    if (inside(left, check * x, &a) && inside(right, rig * (check * x), &b)) {
      pl.push_back(a);
      pr.push_back(b);
    }
  }
  ASSERT_GE(pl.size(), 20u);
  EXPECT_LT(EpipolarRms(r.stereo.left, r.stereo.right, r.stereo.T_right_left, pl, pr), 0.2);  // noise 0.15 px
  // The experiment runs on such pairs too (the plain runs' metric depth step with each
  // pair's own neighbours); its runs differ, and their T spreads stay small.
  const auto e = StereoRepeatabilityExperiment(pairs, left.width(), left.height(), 3, o);
  ASSERT_EQ(e.repeatable.size(), 3u);
  ASSERT_EQ(e.plain.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(e.T_variance_plain[k], 0) << k;
    EXPECT_LT(std::sqrt(e.T_variance_plain[k]), 2.0) << k;
    EXPECT_LT(std::sqrt(e.T_variance_repeatable[k]), 2.0) << k;
  }
  EXPECT_NE(e.plain[0].T[0], e.plain[1].T[0]);
}

}  // namespace
}  // namespace flexvi
