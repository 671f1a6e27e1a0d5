// The bootstrap over independent items (a camera's views, a rig's pairs, a hand-eye
// setup's poses), one driver for every solver: resamples of n items drawn with
// replacement from a seed, each solved by the caller (in parallel, on up to `threads`
// threads), the figures of those that solved kept in the order drawn. Deterministic for
// a seed whatever the number of threads.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "flexvi/core/progress.h"

namespace flexvi {

// Bootstrap resamples of n items: how many times each item is drawn (n draws with
// replacement, std::mt19937_64 seeded with `seed`, std::uniform_int_distribution), `samples`
// of them; a draw with fewer than `min_distinct` distinct items is drawn again (1: never).
std::vector<std::vector<int>> BootstrapCounts(int n, int samples, uint64_t seed, int min_distinct);

// Sample standard deviation (n - 1) of each column over the rows.
std::vector<double> ColumnStdDev(const std::vector<std::vector<double>>& rows);

struct BootstrapSettings {
  int samples = 100;       // resamples drawn
  uint64_t seed = 1;       // same seed, same draws, same figures
  int min_distinct = 1;    // see BootstrapCounts
  int threads = 0;         // resamples solved in parallel; 0: all cores
  // Called as resamples complete: ("bootstrap", done, total), from worker threads; may be
  // empty. An exception it throws stops the bootstrap and reaches the caller.
  ProgressFn progress;
  // Polled before each resample; when it returns true the remaining resamples are skipped
  // and RunBootstrap throws flexvi::Error("interrupted"). Empty: never.
  std::function<bool()> interrupted;
};

// One resample: its draw index (0 .. samples - 1, for a caller that keeps more than the
// figures) and `counts` (how many times each item was drawn) to its figures. Returns
// whether its solve converged; throws flexvi::Error when it cannot be solved (left out).
using ResampleSolver =
    std::function<bool(size_t draw, const std::vector<int>& counts, std::vector<double>* figures)>;

struct BootstrapRun {
  std::vector<std::vector<double>> figures;  // of the resamples that solved, in draw order
  std::vector<size_t> solved_draws;          // the draw index of each row of `figures`
  int drawn = 0;                             // resamples drawn
  int failed = 0;                            // drawn but not solved (left out)
  int not_converged = 0;                     // solved, but stopped before converging
};

BootstrapRun RunBootstrap(int n, const BootstrapSettings& settings, const ResampleSolver& solve);

}  // namespace flexvi
