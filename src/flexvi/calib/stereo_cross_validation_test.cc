// Stereo cross-validation: a rig whose model is right gives ratios of 1 within their
// standard errors; a board twist the bow lacks, one part near and one far, gives more.
#include "flexvi/calib/stereo_cross_validation.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "flexvi/calib/board_extent.h"
#include "flexvi/core/error.h"
#include "flexvi/synth/render.h"

namespace flexvi {
namespace {

const Pattern kBoard = Pattern::Parse("chessboard:9x7:20");

// `count` pairs of a rig 120 mm wide, the board twisted by z = twist xn yn (target unit),
// Gaussian noise of noise_px a coordinate, poses from `sampling`.
std::vector<StereoPairObservations> RigPairs(int count, double twist, double noise_px, uint64_t seed,
                                             const PoseSamplingOptions& sampling = {}) {
  const Camera left = ExampleCamera();
  Camera right = ExampleCamera();
  right.mutable_params()[0] = 2610;
  right.mutable_params()[2] = 700;
  const Rigid3 T_right_left = Rigid3::FromAxisAngle(Eigen::Vector3d(0.01, -0.08, 0.005), Eigen::Vector3d(-120, 2, 5));
  std::mt19937 rng(static_cast<uint32_t>(seed));
  std::normal_distribution<double> noise(0, noise_px);
  BoardExtent extent = BoardExtent::Empty();
  for (const auto& p : kBoard.Points()) extent.Include(p);
  std::vector<StereoPairObservations> pairs;
  int i = 0;
  for (const Rigid3& pose : RandomTargetPoses(left, kBoard, count, seed, sampling)) {
    StereoPairObservations p{"l" + std::to_string(i), "r" + std::to_string(i), kBoard.Points(), {}, {}};
    ++i;
    for (const auto& x : p.object_points) {
      const Eigen::Vector3d q = pose * Eigen::Vector3d(x.x(), x.y(), twist * extent.Xn(x.x()) * extent.Yn(x.y()));
      p.left_points.push_back(left.Project(q) + Eigen::Vector2d(noise(rng), noise(rng)));
      p.right_points.push_back(right.Project(T_right_left * q) + Eigen::Vector2d(noise(rng), noise(rng)));
    }
    pairs.push_back(p);
  }
  return pairs;
}

StereoCrossValidationOptions Quick() {
  StereoCrossValidationOptions o;
  o.max_runs = 40;
  return o;
}

void Print(const char* what, const StereoCrossValidationResult& r) {
  std::printf("%s: left %.4f/%.4f = %.2f +- %.2f, right %.2f +- %.2f, rig %.4f/%.4f = %.2f +- %.2f at %.0f mm, "
              "%d runs; %s\n",
              what, r.overall.left.observed_px, r.overall.left.noise_only_px, r.overall.left.ratio,
              r.overall.left.ratio_se, r.overall.right.ratio, r.overall.right.ratio_se, r.overall.rig.observed_px,
              r.overall.rig.noise_only_px, r.overall.rig.ratio, r.overall.rig.ratio_se, r.transfer_depth, r.runs,
              r.verdict.c_str());
}

TEST(StereoCrossValidationTest, RightModelGivesRatiosOfOne) {
  const auto pairs = RigPairs(30, 0.0, 0.2, 5);
  const StereoCrossValidationResult r = CrossValidateStereo(pairs, 1360, 1024, Quick());
  Print("right model", r);
  ASSERT_EQ(r.parts.size(), 2u);
  for (const auto* m : {&r.overall.left, &r.overall.right, &r.overall.rig})
    EXPECT_NEAR(m->ratio, 1.0, 3 * m->ratio_se);
  // The simulated noise is the noise given (0.2 px a coordinate), for both cameras.
  for (const auto& p : r.parts) {
    EXPECT_NEAR(p.left_sigma_px, 0.2, 0.025);
    EXPECT_NEAR(p.right_sigma_px, 0.2, 0.025);
  }
  EXPECT_GT(r.transfer_depth, 450);
  EXPECT_LT(r.transfer_depth, 900);
  EXPECT_NE(r.verdict.find("agree"), std::string::npos) << r.verdict;
}

TEST(StereoCrossValidationTest, BoardTwistTheBowLacksGivesRatiosAboveTwo) {
  PoseSamplingOptions near, far;
  near.max_distance = 550;
  far.min_distance = 800;
  far.max_distance = 1000;
  auto pairs = RigPairs(15, 0.3, 0.1, 6, near);
  const auto far_pairs = RigPairs(15, 0.3, 0.1, 7, far);
  pairs.insert(pairs.end(), far_pairs.begin(), far_pairs.end());
  const StereoCrossValidationResult r = CrossValidateStereo(pairs, 1360, 1024, Quick());
  Print("twist", r);
  EXPECT_GT(r.overall.left.ratio, 2.0);
  EXPECT_GT(r.overall.right.ratio, 2.0);
  EXPECT_NE(r.verdict.find("disagree"), std::string::npos) << r.verdict;
}

TEST(StereoCrossValidationTest, TooFewPairsAPartIsOneLine) {
  const auto pairs = RigPairs(8, 0.0, 0.2, 5);
  try {
    CrossValidateStereo(pairs, 1360, 1024, Quick());
    ADD_FAILURE() << "8 pairs in 2 parts of at least 5 were accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("8 pairs cannot be split into 2 parts of at least 5 pairs"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace flexvi
