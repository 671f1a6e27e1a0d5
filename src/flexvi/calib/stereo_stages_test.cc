// The stages of CalibrateStereo one by one, against the synthetic truth they must recover,
// and the two rules it shares with the camera solver (target pose, corner rejection).
#include "flexvi/calib/stereo_stages.h"

#include <gtest/gtest.h>

#include <random>

#include "flexvi/calib/corner_outliers.h"
#include "flexvi/calib/stereo_geometry.h"
#include "flexvi/calib/target_pose.h"
#include "flexvi/core/error.h"
#include "flexvi/synth/render.h"

namespace flexvi {
namespace {

const Pattern kBoard = Pattern::Parse("chessboard:9x7:20");

struct SyntheticRig {
  Camera left = ExampleCamera(), right = ExampleCamera();
  Rigid3 T_right_left = Rigid3::FromAxisAngle(Eigen::Vector3d(0.01, -0.08, 0.005), Eigen::Vector3d(-120, 2, 5));
  std::vector<Rigid3> poses;  // T_left_target
  std::vector<StereoPairObservations> pairs;
};

// Pairs of the whole board (or, with `partial`, the first whole and the others with every
// third corner dropped in turn), projected with Gaussian pixel noise of `noise_px`.
SyntheticRig MakeRig(int count, bool partial = false, double noise_px = 0.1) {
  SyntheticRig s;
  s.right.mutable_params()[0] = 2610;
  s.right.mutable_params()[2] = 700;
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0, noise_px > 0 ? noise_px : 1.0);
  const double gain = noise_px > 0 ? 1.0 : 0.0;
  PoseSamplingOptions po;
  po.min_distance = 600;
  s.poses = RandomTargetPoses(s.left, kBoard, count, 8, po);
  for (size_t v = 0; v < s.poses.size(); ++v) {
    StereoPairObservations p{"l" + std::to_string(v), "r" + std::to_string(v), {}, {}, {}};
    const auto points = kBoard.Points();
    for (size_t i = 0; i < points.size(); ++i) {
      if (partial && v > 0 && (i + v) % 3 == 0 && i > 9 * static_cast<size_t>(v % 4)) continue;
      p.object_points.push_back(points[i]);
      p.left_points.push_back(s.left.Project(s.poses[v] * points[i]) + gain * Eigen::Vector2d(noise(rng), noise(rng)));
      p.right_points.push_back(s.right.Project(s.T_right_left * (s.poses[v] * points[i])) +
                               gain * Eigen::Vector2d(noise(rng), noise(rng)));
    }
    s.pairs.push_back(p);
  }
  return s;
}

TEST(TargetPoseTest, RecoversThePoseThroughDistortionAndRefusesTooFewPoints) {
  const SyntheticRig s = MakeRig(4);
  for (size_t v = 0; v < s.pairs.size(); ++v) {
    const Rigid3 refined = SolveTargetPose(s.left, s.pairs[v].object_points, s.pairs[v].left_points);
    EXPECT_LT(TranslationDistance(refined, s.poses[v]), 0.2) << v;
    EXPECT_LT(RotationAngleBetween(refined, s.poses[v]), 1e-3) << v;
    // IPPE alone is the start of a solver: close, but no closer than the refined pose.
    const Rigid3 closed = SolveTargetPose(s.left, s.pairs[v].object_points, s.pairs[v].left_points,
                                          TargetPoseRefinement::kNone);
    EXPECT_LT(TranslationDistance(closed, s.poses[v]), 5.0) << v;
  }
  const std::vector<Eigen::Vector3d> three(s.pairs[0].object_points.begin(), s.pairs[0].object_points.begin() + 3);
  const std::vector<Eigen::Vector2d> pixels(s.pairs[0].left_points.begin(), s.pairs[0].left_points.begin() + 3);
  EXPECT_THROW(SolveTargetPose(s.left, three, pixels), Error);
}

TEST(StereoStagesTest, MedoidRigIgnoresAMinorityOfWrongPairs) {
  const SyntheticRig s = MakeRig(9);
  stereo_stages::PairRigs rigs = stereo_stages::RigsFromEachCamera(s.pairs, s.left, s.right);
  ASSERT_EQ(rigs.T_right_left.size(), 9u);
  for (const auto& r : rigs.T_right_left) EXPECT_LT(TranslationDistance(r, s.T_right_left), 3.0);
  // Three pairs whose boards moved between the exposures by 30 to 90 mm.
  for (int v : {1, 4, 6})
    rigs.T_right_left[v] = Rigid3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(30.0 * (v % 3 + 1), 0, 0)) *
                           rigs.T_right_left[v];
  const Rigid3 medoid = stereo_stages::MedoidRig(rigs.T_right_left);
  EXPECT_LT(TranslationDistance(medoid, s.T_right_left), 3.0);
  EXPECT_THROW(stereo_stages::MedoidRig({}), Error);
}

TEST(StereoStagesTest, RenumbersExactlyTheRightViewsNumberedFromTheOtherEnd) {
  SyntheticRig s = MakeRig(8);
  for (int v : {2, 5}) std::reverse(s.pairs[v].right_points.begin(), s.pairs[v].right_points.end());
  stereo_stages::PairRigs rigs = stereo_stages::RigsFromEachCamera(s.pairs, s.left, s.right);
  EXPECT_GT(RotationAngleBetween(rigs.T_right_left[2], s.T_right_left), 3.0);  // turned by about 180 degrees
  const Rigid3 medoid = stereo_stages::MedoidRig(rigs.T_right_left);
  const auto renumbered = stereo_stages::RenumberReversedRightViews(s.left, s.right, medoid, &s.pairs, &rigs);
  EXPECT_EQ(renumbered, (std::vector<int>{2, 5}));
  for (int v : {2, 5}) EXPECT_LT(TranslationDistance(rigs.T_right_left[v], s.T_right_left), 3.0) << v;
  // Done again, nothing is left to renumber.
  EXPECT_TRUE(stereo_stages::RenumberReversedRightViews(s.left, s.right, medoid, &s.pairs, &rigs).empty());
}

TEST(StereoStagesTest, GateRejectsPairsBeyondThreeMediansWithTheReason) {
  StereoCalibrationOptions o;
  std::vector<StereoPairReport> reports(6);
  reports[4].epipolar_rms_px = 0.4;
  // The middle value (of six, the upper) is 0.31 px: the gate is max(0.8, 3 x 0.31) = 0.93 px.
  const std::vector<double> rms = {0.25, 0.3, 0.31, 0.2, 2.5, 0.89};
  EXPECT_EQ(stereo_stages::GateSimultaneousPairs(rms, 0, o, &reports), (std::vector<int>{0, 1, 2, 3, 5}));
  EXPECT_FALSE(reports[4].used);
  EXPECT_NE(reports[4].reason.find("RMS 2.50 px, above the gate 0.93 px"), std::string::npos) << reports[4].reason;
  EXPECT_NE(reports[4].reason.find("epipolar RMS 0.40 px"), std::string::npos);
  o.reject_inconsistent_pairs = false;
  EXPECT_EQ(stereo_stages::GateSimultaneousPairs(rms, 0, o, &reports).size(), 6u);
  EXPECT_TRUE(reports[4].reason.empty());
}

// Most pairs not simultaneous: 3 medians (3 x 3.7 px) would pass them all; the views' own
// noise (0.15 px) caps the gate at max(0.8, 6 x 0.15) = 0.9 px.
TEST(StereoStagesTest, GateIsCappedByTheViewsOwnNoiseWhenMostPairsMoved) {
  StereoCalibrationOptions o;
  std::vector<StereoPairReport> reports(7);
  const std::vector<double> rms = {0.2, 3.7, 4.1, 0.85, 5.0, 3.9, 0.95};
  EXPECT_EQ(stereo_stages::GateSimultaneousPairs(rms, 0, o, &reports).size(), 7u);  // uncapped: 11.1 px
  EXPECT_EQ(stereo_stages::GateSimultaneousPairs(rms, 0.15, o, &reports), (std::vector<int>{0, 3}));
  EXPECT_NE(reports[6].reason.find("RMS 0.95 px, above the gate 0.90 px"), std::string::npos) << reports[6].reason;
}

// With partial views each pair has its own points, so its own neighbour indices; the
// spacing is the board's (the smallest over all pairs), not a sparse pair's own.
TEST(StereoStagesTest, NeighboursOfPartialPairsAreTheirOwnAtTheBoardsSpacing) {
  const SyntheticRig s = MakeRig(6, true);
  ASSERT_LT(s.pairs[1].object_points.size(), s.pairs[0].object_points.size());
  const auto nb = stereo_stages::NeighboursOfEachPair(s.pairs);
  EXPECT_DOUBLE_EQ(nb.spacing, 20.0);
  ASSERT_EQ(nb.per_pair.size(), s.pairs.size());
  for (size_t v = 0; v < s.pairs.size(); ++v) {
    EXPECT_GT(nb.per_pair[v].size(), 20u) << v;
    for (const auto& [a, b] : nb.per_pair[v]) {
      ASSERT_LT(static_cast<size_t>(b), s.pairs[v].object_points.size());
      EXPECT_NEAR((s.pairs[v].object_points[a] - s.pairs[v].object_points[b]).norm(), 20.0, 1e-9);
    }
  }
  // The whole board: 8 x 7 along the rows, 9 x 6 along the columns.
  EXPECT_EQ(TargetNeighbourPairs(kBoard.Points()).size(), static_cast<size_t>(8 * 7 + 9 * 6));
}

// With partial views and exact pixels, the metric depth step finds nothing to correct: the
// mean neighbour-distance error is zero at the truth, and the scale stays 1 (it uses each
// pair's own neighbours; with the first pair's, it read past the end of a shorter pair).
TEST(StereoStagesTest, MetricStepWithPartialViewsLeavesExactDataAtTheTruth) {
  const SyntheticRig s = MakeRig(24, true, 0.0);
  StereoCalibrationOptions o;
  o.metric_cv_folds = 0;  // apply the step: the stage itself is under test
  o.mono.compute_std_dev = false;
  const StereoCalibrationResult r = CalibrateStereo(s.pairs, s.left, s.right, o);
  std::printf("metric step: scale %.8f, bias %+.2e -> %+.2e mm, fx %.4f %.4f (true %.1f %.1f)\n", r.focal_scale,
              r.metric_bias_before, r.metric_bias_after, r.left.fx(), r.right.fx(), s.left.fx(), s.right.fx());
  EXPECT_TRUE(r.metric_computed);
  EXPECT_EQ(r.pairs_used, 24);
  EXPECT_LT(std::abs(r.metric_bias_before), 1e-5);
  EXPECT_LT(std::abs(r.metric_bias_after), 1e-5);
  EXPECT_NEAR(r.focal_scale, 1.0, 1e-5);
  EXPECT_NEAR(r.left.fx(), s.left.fx(), 0.05);
  EXPECT_NEAR(r.right.fx(), s.right.fx(), 0.05);
  EXPECT_LT(TranslationDistance(r.T_right_left, s.T_right_left), 0.01);
}

TEST(CornerOutliersTest, RejectsTheOutlierAcrossGroupsAndKeepsTheMinimum) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.1);
  std::vector<std::vector<double>> residuals(3);
  std::vector<std::vector<char>> flags(3);
  for (int g = 0; g < 3; ++g)
    for (int i = 0; i < 40; ++i) residuals[g].push_back(std::hypot(noise(rng), noise(rng)));
  residuals[1][7] = 3.0;
  for (int g = 0; g < 3; ++g) flags[g].assign(40, 1);
  flags[2][5] = 0;
  residuals[2][5] = 50;  // already inactive: neither counted nor rejected again
  std::vector<std::vector<char>*> active = {&flags[0], &flags[1], &flags[2]};
  const auto rejected = RejectCornerOutliers(residuals, active, {3.0, 0.5, 6});
  ASSERT_EQ(rejected.size(), 1u);
  EXPECT_EQ(rejected[0].group, 1);
  EXPECT_EQ(rejected[0].point, 7);
  EXPECT_DOUBLE_EQ(rejected[0].residual_px, 3.0);
  EXPECT_EQ(flags[1][7], 0);
  // A group at its minimum keeps its corners however large their residuals.
  std::vector<std::vector<double>> few = {{5, 5, 5, 5, 5, 5, 5}, std::vector<double>(60, 0.1)};
  std::vector<std::vector<char>> few_flags = {std::vector<char>(7, 1), std::vector<char>(60, 1)};
  const auto kept = RejectCornerOutliers(few, {&few_flags[0], &few_flags[1]}, {3.0, 0.5, 6});
  EXPECT_EQ(kept.size(), 1u);  // one of the seven, down to six
  EXPECT_TRUE(RejectCornerOutliers(few, {&few_flags[0], &few_flags[1]}, {0.0, 0.5, 6}).empty());  // off
}

}  // namespace
}  // namespace flexvi
