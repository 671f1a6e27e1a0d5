#include "flexvi/experiments/true_intrinsics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <set>

#include "flexvi/core/files.h"
#include "flexvi/synth/projected_views.h"
#include "flexvi/target/detect.h"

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
  EXPECT_EQ(r.subset_start, "the calibration of all 60 views");
}

// Each subset's solve from the whole set's calibration reaches the optimum its closed form
// reaches: every run's parameters within 1e-3 of the runs' spread, on `views`.
void ExpectWarmStartsReachTheClosedFormsOptimum(const std::vector<ViewObservations>& views, int width, int height,
                                                TrueIntrinsicsOptions o) {
  o.start_from_all_views = true;
  const auto warm = EstimateTrueIntrinsics(views, width, height, o);
  EXPECT_EQ(warm.subset_start, "the calibration of all " + std::to_string(views.size()) + " views");
  o.start_from_all_views = false;
  const auto cold = EstimateTrueIntrinsics(views, width, height, o);
  EXPECT_EQ(cold.subset_start, "Zhang's closed form");
  ASSERT_EQ(warm.runs.size(), cold.runs.size());
  EXPECT_EQ(warm.failures.size(), cold.failures.size());
  double worst = 0;
  for (size_t i = 0; i < warm.runs.size(); ++i)
    for (int c = 0; c < kTrueIntrinsicsColumns; ++c) {
      ASSERT_EQ(std::isnan(warm.runs[i][c]), std::isnan(cold.runs[i][c])) << "subset " << i;
      if (std::isnan(cold.runs[i][c])) continue;
      const double spread = cold.fits[c].std;
      ASSERT_GT(spread, 0);
      worst = std::max(worst, std::abs(warm.runs[i][c] - cold.runs[i][c]) / spread);
    }
  std::printf("%zu subsets: largest difference of a run's parameter, warm against closed-form start: %.2g spreads\n",
              warm.runs.size(), worst);
  EXPECT_LT(worst, 1e-3);
  EXPECT_EQ(warm.runs_kept, cold.runs_kept);
}

TEST(TrueIntrinsicsTest, SubsetsFromTheWholeSetEqualSubsetsFromTheClosedForm) {
  const Camera truth = ExampleCamera();
  const auto views = ProjectedViews(truth, Pattern::Parse("chessboard:9x7:20"), 40, 0.3, 5);
  TrueIntrinsicsOptions o;
  o.num_subsets = 60;
  ExpectWarmStartsReachTheClosedFormsOptimum(views, truth.width(), truth.height(), o);
  o.calibration = MonoCalibrationOptions();  // the default model: bow, corner rejection
  o.calibration.compute_std_dev = false;
  ExpectWarmStartsReachTheClosedFormsOptimum(views, truth.width(), truth.height(), o);
  // Options that hold a parameter fixed start from the closed form.
  o.calibration.fix_k3 = true;
  EXPECT_EQ(EstimateTrueIntrinsics(views, truth.width(), truth.height(), o).subset_start, "Zhang's closed form");
}

}  // namespace
}  // namespace flexvi

namespace flexvi {
namespace {

// Issue 9: true-intrinsics' std dev of the means (the subsets' spread x sqrt(n / N)) must
// predict how much the means of independent image sets scatter. Camera 1's 120 real views
// are split into 4 disjoint sets of 30, four times over; on each set the experiment runs
// as the CLI does, with 30 subsets of 12 (ratios 0.83-1.07; with 100 subsets and 5
// partitions 0.82-0.90); the scatter of the 4 sets' means against the RMS of
// their predicted std devs, pooled over the partitions, for fx, fy, cx and cy: within a
// factor 1.5 either way.
// The same on camera 1's real views, as the command runs it (12-view subsets, OpenCV's
// model, function tolerance 1e-9).
TEST(TrueIntrinsicsRealTest, SubsetsFromTheWholeSetEqualSubsetsFromTheClosedForm) {
  const std::string dir = std::string(FLEXVI_SHARED_DATA) + "/stereo-chessboard-9x7";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "no ../shared/data (real images); skipped";
  const Pattern board = Pattern::Parse("chessboard:9x7:20");
  const auto detections = DetectImageSet(ExpandImageSet(dir + "/cam1_*.jpg"), board, DetectorOptions());
  const auto views = ViewsFromDetections(board, detections);
  TrueIntrinsicsOptions o;
  o.num_subsets = 200;
  o.calibration.function_tolerance = 1e-9;
  ExpectWarmStartsReachTheClosedFormsOptimum(views, detections[0].width, detections[0].height, o);
}

TEST(TrueIntrinsicsRealTest, StdOfMeanPredictsScatterOfDisjointSets) {
  const std::string dir = std::string(FLEXVI_SHARED_DATA) + "/stereo-chessboard-9x7";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "no ../shared/data (real images); skipped";
  const Pattern board = Pattern::Parse("chessboard:9x7:20");
  const auto detections = DetectImageSet(ExpandImageSet(dir + "/cam1_*.jpg"), board, DetectorOptions());
  const auto views = ViewsFromDetections(board, detections);
  ASSERT_GE(views.size(), 115u);
  const int sets = 4, partitions = 4;
  const int set_size = static_cast<int>(views.size()) / sets;  // 30 with all 120 views found
  std::array<double, 4> scatter_var{}, predicted_sq{};
  std::mt19937 rng(11);
  for (int p = 0; p < partitions; ++p) {
    std::vector<int> order(views.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::shuffle(order.begin(), order.end(), rng);
    std::vector<std::array<double, 4>> means;
    for (int k = 0; k < sets; ++k) {
      std::vector<ViewObservations> set;
      for (int i = 0; i < set_size; ++i) set.push_back(views[order[k * set_size + i]]);
      TrueIntrinsicsOptions o;
      o.seed = 100 + p * sets + k;
      o.num_subsets = 30;  // enough for the spread; the CLI's 100 would take 3x longer
      const auto r = EstimateTrueIntrinsics(set, detections[0].width, detections[0].height, o);
      means.push_back({r.fits[1].mean, r.fits[2].mean, r.fits[3].mean, r.fits[4].mean});
      for (int c = 0; c < 4; ++c) predicted_sq[c] += r.fits[1 + c].std_of_mean * r.fits[1 + c].std_of_mean;
    }
    for (int c = 0; c < 4; ++c) {
      double mean = 0, var = 0;
      for (const auto& m : means) mean += m[c] / sets;
      for (const auto& m : means) var += (m[c] - mean) * (m[c] - mean) / (sets - 1);
      scatter_var[c] += var / partitions;
    }
  }
  const char* names[] = {"fx", "fy", "cx", "cy"};
  for (int c = 0; c < 4; ++c) {
    const double predicted = std::sqrt(predicted_sq[c] / (sets * partitions));
    const double scatter = std::sqrt(scatter_var[c]);
    const double ratio = predicted / scatter;
    std::printf("%s: predicted std of the mean %.3f px, scatter of disjoint sets' means %.3f px, ratio %.2f\n",
                names[c], predicted, scatter, ratio);
    EXPECT_GT(ratio, 1 / 1.5) << names[c];
    EXPECT_LT(ratio, 1.5) << names[c];
  }
}

}  // namespace
}  // namespace flexvi
