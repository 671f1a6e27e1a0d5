#include "flexvi/experiments/true_intrinsics_experiment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "flexvi/core/error.h"
#include "flexvi/synth/projected_views.h"
#include "flexvi/synth/render.h"

namespace flexvi {
namespace {

const Pattern kPattern = Pattern::Parse("chessboard:9x7:20");

TEST(TrueIntrinsicsExperimentTest, SubsetSizesParseOrFailWithTheText) {
  EXPECT_EQ(ParseSubsetSizes("8,12,20"), (std::vector<int>{8, 12, 20}));
  EXPECT_THROW(ParseSubsetSizes("8,x"), Error);
  EXPECT_THROW(ParseSubsetSizes("8,12abc"), Error);
  EXPECT_THROW(ParseSubsetSizes("99999999999999999999"), Error);
  TrueIntrinsicsChoices c;
  c.sizes = {2};
  EXPECT_THROW(c.Check(), Error);
}

TEST(TrueIntrinsicsExperimentTest, MeansNearTheTruthWithTheAllImagesCalibrationsAndTheSpreadBySize) {
  const Camera truth = ExampleCamera();
  const auto views = ProjectedViews(truth, kPattern, 30, 0.2, 7);
  TrueIntrinsicsChoices c;
  c.runs = 20;
  c.size = 10;
  c.sizes = {6, 15};
  std::vector<std::string> stages;
  const TrueIntrinsicsExperiment e = RunTrueIntrinsicsExperiment(
      kPattern, views, truth.width(), truth.height(), c, [&](const std::string& stage, size_t done, size_t total) {
        if (done == total) stages.push_back(stage);
      });
  EXPECT_EQ(e.views, 30u);
  EXPECT_EQ(e.result.runs.size(), 20u);
  // The flat model is right for projected (flat) views: means and both all-images solves
  // sit at the truth.
  EXPECT_NEAR(e.result.fits[1].mean, truth.fx(), 3 * e.result.fits[1].std + 0.5);
  EXPECT_NEAR(e.all_images.camera.fx(), truth.fx(), 2.0);
  ASSERT_TRUE(e.default_all.has_value());
  EXPECT_NEAR(e.default_all->camera.fx(), truth.fx(), 2.0);
  ASSERT_EQ(e.spread.size(), 2u);
  // Fewer images a subset, more spread.
  EXPECT_GT(e.spread[0].std[1], e.spread[1].std[1]);
  EXPECT_NE(std::find(stages.begin(), stages.end(), "subset size 15"), stages.end());
  c.full_model = true;
  c.sizes.clear();
  c.runs = 3;
  EXPECT_FALSE(RunTrueIntrinsicsExperiment(kPattern, views, truth.width(), truth.height(), c).default_all.has_value());
}

}  // namespace
}  // namespace flexvi
