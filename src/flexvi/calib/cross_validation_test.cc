#include "flexvi/calib/cross_validation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/calib/board_extent.h"
#include "flexvi/synth/projected_views.h"
#include "flexvi/synth/render.h"
#include "flexvi/target/detect.h"

namespace flexvi {
namespace {

const Pattern kBoard = Pattern::Parse("chessboard:9x7:20");

CrossValidationOptions QuickOptions() {
  CrossValidationOptions o;
  o.max_runs = 60;
  o.target_relative_se = 0.05;
  return o;
}

// The truth is the model fitted (OpenCV's 5 terms), the corners carry Gaussian noise only:
// the observed difference is one more draw of the noise-only one, ratio 1 within 3 of its
// standard errors; and the noise the simulation used is the noise rendered.
TEST(CrossValidationTest, RightModelGivesRatioOne) {
  const Camera truth = ExampleCamera();
  for (const uint64_t seed : {3, 4}) {
    const auto views = ProjectedViews(truth, kBoard, 40, 0.2, seed);
    CrossValidationOptions o = QuickOptions();
    o.seed = seed;
    const CrossValidationResult r = CrossValidateCamera(views, truth.width(), truth.height(), o);
    std::printf("seed %d: observed %.4f noise-only %.4f ratio %.3f +- %.3f runs %d\n", int(seed),
                r.overall.observed_px, r.overall.noise_only_px, r.overall.ratio, r.overall.ratio_se, r.runs);
    EXPECT_NEAR(r.overall.ratio, 1.0, 3 * r.overall.ratio_se);
    EXPECT_TRUE(r.noise_only_relative_se < 0.05 || r.runs == o.max_runs) << r.noise_only_relative_se;
    ASSERT_EQ(r.parts.size(), 2u);
    for (const auto& p : r.parts) EXPECT_NEAR(p.noise_sigma_px, 0.2, 0.02);
    EXPECT_NE(r.verdict.find("agree"), std::string::npos) << r.verdict;
  }
}

// Views of a board twisted by z = t xn yn (target unit; xn, yn in [-1, 1] across the
// points), which the two-term bow cannot take up, projected through `camera` with noise.
std::vector<ViewObservations> TwistedBoardViews(const Camera& camera, int count, double twist, double noise_px,
                                                uint64_t seed, const PoseSamplingOptions& sampling = {}) {
  std::mt19937 rng(static_cast<uint32_t>(seed));
  std::normal_distribution<double> noise(0, noise_px);
  BoardExtent extent = BoardExtent::Empty();
  for (const auto& p : kBoard.Points()) extent.Include(p);
  std::vector<ViewObservations> views;
  for (const Rigid3& pose : RandomTargetPoses(camera, kBoard, count, seed, sampling)) {
    ViewObservations v;
    v.object_points = kBoard.Points();
    for (const auto& p : v.object_points) {
      const Eigen::Vector3d q(p.x(), p.y(), twist * extent.Xn(p.x()) * extent.Yn(p.y()));
      v.image_points.push_back(camera.Project(pose * q) + Eigen::Vector2d(noise(rng), noise(rng)));
    }
    views.push_back(v);
  }
  return views;
}

// Model error injected: a board twist of 0.3 mm the two-term bow lacks, one part of the
// views near, the other far: the misfit bends each part's model differently, and the
// parts disagree beyond noise. (A lens term the model lacks, both parts covering the image
// alike, is fitted alike by both and not seen: docs/validation.md.)
TEST(CrossValidationTest, BoardTwistGivesRatioAboveTwo) {
  const Camera example = ExampleCamera();
  CrossValidationOptions o = QuickOptions();
  PoseSamplingOptions near, far;
  near.max_distance = 550;
  far.min_distance = 800;
  far.max_distance = 1000;
  auto twisted = TwistedBoardViews(example, 30, 0.3, 0.1, 5, near);
  for (auto& v : TwistedBoardViews(example, 30, 0.3, 0.1, 6, far)) twisted.push_back(v);
  const CrossValidationResult r = CrossValidateCamera(twisted, example.width(), example.height(), o);
  std::printf("twist: observed %.4f noise-only %.4f ratio %.3f +- %.3f, model error %.3f px, runs %d\n",
              r.overall.observed_px, r.overall.noise_only_px, r.overall.ratio, r.overall.ratio_se,
              r.overall.model_error_px, r.runs);
  EXPECT_GT(r.overall.ratio, 2.0);
  EXPECT_GT(r.overall.model_error_px, 0.0);
  EXPECT_NE(r.verdict.find("disagree"), std::string::npos) << r.verdict;
}

TEST(CrossValidationTest, SameSeedSameFiguresOtherSeedOthers) {
  const Camera truth = ExampleCamera();
  const auto views = ProjectedViews(truth, kBoard, 24, 0.2, 7);
  CrossValidationOptions o = QuickOptions();
  o.max_runs = 30;
  o.parts = 3;
  o.split = ViewSplit::kInterleaved;
  o.seed = 11;
  o.threads = 2;
  const CrossValidationResult a = CrossValidateCamera(views, truth.width(), truth.height(), o);
  o.threads = 1;  // the threads do not change the figures
  const CrossValidationResult b = CrossValidateCamera(views, truth.width(), truth.height(), o);
  EXPECT_EQ(a.runs, b.runs);
  EXPECT_EQ(a.overall.noise_only_px, b.overall.noise_only_px);
  EXPECT_EQ(a.overall.ratio_se, b.overall.ratio_se);
  ASSERT_EQ(a.pairs.size(), 3u);
  for (size_t i = 0; i < a.pairs.size(); ++i) EXPECT_EQ(a.pairs[i].noise_only_px, b.pairs[i].noise_only_px);
  o.seed = 12;
  const CrossValidationResult c = CrossValidateCamera(views, truth.width(), truth.height(), o);
  EXPECT_NE(a.overall.noise_only_px, c.overall.noise_only_px);
  EXPECT_EQ(a.overall.observed_px, c.overall.observed_px);  // the real parts do not depend on it
}

TEST(CrossValidationTest, SplitsAsAsked) {
  CrossValidationOptions o;
  o.parts = 3;
  const auto c = SplitViews(13, o);
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c[0], (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(c[1], (std::vector<int>{5, 6, 7, 8}));
  EXPECT_EQ(c[2], (std::vector<int>{9, 10, 11, 12}));
  o.split = ViewSplit::kInterleaved;
  const auto i = SplitViews(13, o);
  EXPECT_EQ(i[0], (std::vector<int>{0, 3, 6, 9, 12}));
  EXPECT_EQ(i[2], (std::vector<int>{2, 5, 8, 11}));
  o.parts = 4;
  EXPECT_THROW(SplitViews(15, o), Error);  // 3 views a part
  EXPECT_NO_THROW(SplitViews(16, o));
}

// Camera 1 of the real stereo captures, split in capture order into two halves: the ratio
// is recorded in docs/validation.md. The issue measured about 3 on other captures of the
// same kind, with OpenCV's solvers and mrcal (an independent measurement of the same
// model error): the halves disagree beyond 2 standard errors of noise. The simulated noise
// is the fit's level a coordinate (RMS / sqrt 2, a little more for the dof).
TEST(CrossValidationRealTest, CaptureOrderHalvesOfCameraOne) {
  const std::string dir = std::string(FLEXVI_SHARED_DATA) + "/stereo-chessboard-9x7";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "no ../shared/data (real images); skipped";
  const auto detections = DetectImageSet(ExpandImageSet(dir + "/cam1_*.jpg"), kBoard, DetectorOptions());
  const auto views = ViewsFromDetections(kBoard, detections);
  ASSERT_GE(views.size(), 100u);
  CrossValidationOptions o;
  const CrossValidationResult r = CrossValidateCamera(views, detections[0].width, detections[0].height, o);
  std::printf("real, cam1, 2 parts in capture order: observed %.4f px, noise-only %.4f px, ratio %.3f +- %.3f, "
              "model error %.3f px, %d runs; %s\n",
              r.overall.observed_px, r.overall.noise_only_px, r.overall.ratio, r.overall.ratio_se,
              r.overall.model_error_px, r.runs, r.verdict.c_str());
  for (const auto& p : r.parts) EXPECT_NEAR(p.noise_sigma_px, p.rms_px / std::sqrt(2.0), 0.2 * p.rms_px);
  EXPECT_GT(r.overall.ratio, 1 + 2 * r.overall.ratio_se);
  EXPECT_TRUE(r.noise_only_relative_se < 0.05 || r.runs == o.max_runs) << r.noise_only_relative_se;
}

}  // namespace
}  // namespace flexvi

