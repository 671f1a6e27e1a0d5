#include "flexvi/experiments/true_intrinsics.h"

#include <gtest/gtest.h>

#include <random>
#include <set>

#include "flexvi/synth/projected_views.h"

namespace flexvi {
namespace {

TEST(DistinctSubsetsTest, NeverRepeatsAndEnumeratesWhenFew) {
  const auto s = DrawDistinctSubsets(30, 5, 200, 7);
  EXPECT_EQ(s.size(), 200u);
  EXPECT_EQ(std::set<std::vector<int>>(s.begin(), s.end()).size(), 200u);
  EXPECT_EQ(s, DrawDistinctSubsets(30, 5, 200, 7));  // deterministic for the seed
  EXPECT_NE(s, DrawDistinctSubsets(30, 5, 200, 8));
  const auto all = DrawDistinctSubsets(6, 3, 100, 1);  // C(6, 3) = 20 <= 100
  EXPECT_EQ(all.size(), 20u);
  EXPECT_EQ(std::set<std::vector<int>>(all.begin(), all.end()).size(), 20u);
}

// On synthetic views with known truth, the fitted means come closer to the truth than a
// single random-subset calibration does (the median run's error), for every camera-matrix
// parameter.
TEST(TrueIntrinsicsTest, MeansBeatASingleSubsetCalibration) {
  const Camera truth = ExampleCamera();
  const Pattern board = Pattern::Parse("chessboard:9x7:20");
  const auto views = ProjectedViews(truth, board, 60, 0.3, 11);
  TrueIntrinsicsOptions o;
  o.num_subsets = 120;
  o.subset_size = 10;
  const auto r = EstimateTrueIntrinsics(views, truth.width(), truth.height(), o);
  EXPECT_EQ(r.runs.size(), 120u);
  EXPECT_GT(r.runs_kept, 100);
  for (int c = 1; c <= 4; ++c) {
    std::vector<double> single;
    for (const auto& row : r.runs) single.push_back(std::abs(row[c] - truth.params()[c - 1]));
    std::nth_element(single.begin(), single.begin() + single.size() / 2, single.end());
    EXPECT_LT(std::abs(r.fits[c].mean - truth.params()[c - 1]), single[single.size() / 2])
        << TrueIntrinsicsColumnNames()[c];
  }
  // The same seed gives the same numbers, whatever the thread count.
  o.threads = 1;
  const auto again = EstimateTrueIntrinsics(views, truth.width(), truth.height(), o);
  EXPECT_EQ(again.fits[1].mean, r.fits[1].mean);
  EXPECT_EQ(again.runs_kept, r.runs_kept);
}

}  // namespace
}  // namespace flexvi
