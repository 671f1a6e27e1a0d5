#include "flexvi/core/bootstrap.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <random>

#include "flexvi/core/error.h"
#include "flexvi/core/parallel.h"

namespace flexvi {

std::vector<std::vector<int>> BootstrapCounts(int n, int samples, uint64_t seed, int min_distinct) {
  Require(n > 0 && samples >= 0, "a bootstrap needs at least one item");
  Require(min_distinct <= n, "a bootstrap cannot ask for more distinct items than there are");
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> pick(0, n - 1);
  std::vector<std::vector<int>> out;
  while (static_cast<int>(out.size()) < samples) {
    std::vector<int> counts(n, 0);
    for (int k = 0; k < n; ++k) ++counts[pick(rng)];
    if (std::count_if(counts.begin(), counts.end(), [](int c) { return c > 0; }) >= min_distinct)
      out.push_back(std::move(counts));
  }
  return out;
}

std::vector<double> ColumnStdDev(const std::vector<std::vector<double>>& rows) {
  if (rows.empty()) return {};
  const size_t m = rows.front().size();
  std::vector<double> mean(m, 0.0), var(m, 0.0);
  for (const auto& r : rows)
    for (size_t j = 0; j < m; ++j) mean[j] += r[j] / rows.size();
  for (const auto& r : rows)
    for (size_t j = 0; j < m; ++j) var[j] += (r[j] - mean[j]) * (r[j] - mean[j]) / std::max<size_t>(1, rows.size() - 1);
  for (auto& v : var) v = std::sqrt(v);
  return var;
}

BootstrapRun RunBootstrap(int n, const BootstrapSettings& s, const ResampleSolver& solve) {
  const auto counts = BootstrapCounts(n, s.samples, s.seed, s.min_distinct);
  std::vector<std::vector<double>> figures(counts.size());
  std::vector<char> solved(counts.size(), 0), converged(counts.size(), 0);
  std::atomic<size_t> done{0};
  ParallelFor(counts.size(), s.threads > 0 ? s.threads : DefaultThreadCount(), [&](size_t b) {
    if (s.interrupted && s.interrupted()) return;
    try {
      converged[b] = solve(b, counts[b], &figures[b]);
    } catch (const Error&) {
      return;  // a resample that cannot be solved: counted below
    }
    solved[b] = 1;
    const size_t finished = ++done;
    if (s.progress) s.progress("bootstrap", finished, counts.size());
  });
  if (s.interrupted && s.interrupted()) throw Error("interrupted");
  BootstrapRun run;
  run.drawn = static_cast<int>(counts.size());
  for (size_t b = 0; b < counts.size(); ++b) {
    if (!solved[b]) {
      ++run.failed;
      continue;
    }
    run.figures.push_back(std::move(figures[b]));
    run.solved_draws.push_back(b);
    run.not_converged += !converged[b];
  }
  return run;
}

}  // namespace flexvi
