#include "flexvi/core/bootstrap.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "flexvi/core/error.h"

namespace flexvi {
namespace {

// The hand-eye bootstrap drew its resamples itself before it used this driver: n indices
// from uniform_int_distribution<size_t>(0, n - 1) on mt19937_64(seed), sorted. The counts
// must be those draws, so that a seed gives the hand-eye std devs it gave before.
TEST(BootstrapTest, CountsAreTheHandEyeDraws) {
  for (size_t n : {3u, 17u, 40u}) {
    std::mt19937_64 rng(7);
    std::uniform_int_distribution<size_t> pick(0, n - 1);
    const auto counts = BootstrapCounts(static_cast<int>(n), 50, 7, 1);
    ASSERT_EQ(counts.size(), 50u);
    for (const auto& c : counts) {
      std::vector<size_t> idx(n);
      for (auto& i : idx) i = pick(rng);
      std::sort(idx.begin(), idx.end());
      std::vector<size_t> from_counts;
      for (size_t i = 0; i < n; ++i)
        for (int k = 0; k < c[i]; ++k) from_counts.push_back(i);
      EXPECT_EQ(from_counts, idx) << n;
    }
  }
}

TEST(BootstrapTest, CountsKeepEnoughDistinctItems) {
  const auto counts = BootstrapCounts(3, 200, 1, 3);
  int total = 0;
  for (const auto& c : counts) {
    EXPECT_EQ(c[0] + c[1] + c[2], 3);
    EXPECT_TRUE(c[0] == 1 && c[1] == 1 && c[2] == 1);  // 3 distinct of 3 draws: each once
    ++total;
  }
  EXPECT_EQ(total, 200);
  EXPECT_THROW(BootstrapCounts(3, 10, 1, 4), Error);
}

// The bootstrap std dev of a mean of n values is the values' spread / sqrt(n) (the
// plug-in estimate: population std dev, divisor n). Independent of the driver: theory.
TEST(BootstrapTest, StdDevOfAMeanIsItsStandardError) {
  const int n = 50;
  std::mt19937 rng(3);
  std::normal_distribution<double> normal(10, 2);
  std::vector<double> x(n);
  for (auto& v : x) v = normal(rng);
  double mean = 0, var = 0;
  for (double v : x) mean += v / n;
  for (double v : x) var += (v - mean) * (v - mean) / n;
  BootstrapSettings s;
  s.samples = 4000;
  const BootstrapRun run = RunBootstrap(n, s, [&](size_t, const std::vector<int>& counts, std::vector<double>* f) {
    double m = 0;
    for (int i = 0; i < n; ++i) m += counts[i] * x[i] / n;
    f->assign(1, m);
    return true;
  });
  ASSERT_EQ(run.figures.size(), 4000u);
  const double sd = ColumnStdDev(run.figures)[0];
  // 4000 resamples: the std dev is known to about 1.1%.
  EXPECT_NEAR(sd / std::sqrt(var / n), 1.0, 0.04);
}

// Same seed, same figures in the same order, whatever the threads; failures are left out
// and counted; an interrupt throws.
TEST(BootstrapTest, DeterministicAndCountsFailures) {
  auto solve = [](size_t, const std::vector<int>& counts, std::vector<double>* f) {
    double s = 0;
    for (size_t i = 0; i < counts.size(); ++i) s += counts[i] * std::sqrt(1.0 + i);
    if (counts[0] == 0 && counts[1] == 0) throw Error("degenerate");
    f->assign({s, static_cast<double>(counts[0])});
    return counts[2] < 3;
  };
  BootstrapSettings s;
  s.samples = 300;
  s.seed = 42;
  s.threads = 1;
  const BootstrapRun one = RunBootstrap(6, s, solve);
  s.threads = 2;
  const BootstrapRun two = RunBootstrap(6, s, solve);
  EXPECT_EQ(one.figures, two.figures);
  EXPECT_EQ(one.solved_draws, two.solved_draws);
  ASSERT_EQ(one.solved_draws.size(), one.figures.size());
  const auto draws = BootstrapCounts(6, 300, 42, 1);
  for (size_t r = 0; r < one.figures.size(); ++r)
    EXPECT_EQ(one.figures[r][1], draws[one.solved_draws[r]][0]);  // each row is its draw's
  EXPECT_EQ(one.drawn, 300);
  // Expected failures: P(neither item 0 nor 1 drawn in 6 draws) = (4/6)^6 = 0.088.
  EXPECT_GT(one.failed, 10);
  EXPECT_LT(one.failed, 45);
  EXPECT_EQ(one.failed + static_cast<int>(one.figures.size()), 300);
  int not_converged = 0;
  for (const auto& c : BootstrapCounts(6, 300, 42, 1))
    not_converged += !(c[0] == 0 && c[1] == 0) && c[2] >= 3;
  EXPECT_EQ(one.not_converged, not_converged);
  s.interrupted = [] { return true; };
  EXPECT_THROW(RunBootstrap(6, s, solve), Error);
}

}  // namespace
}  // namespace flexvi
