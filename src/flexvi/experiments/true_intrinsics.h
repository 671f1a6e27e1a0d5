// "True intrinsics" by distribution fitting (the 2014 method): calibrate on many distinct
// random subsets of the images, fit a normal distribution to every intrinsic parameter,
// drop the runs outside mean +- k sigma in any parameter and refit until none is dropped.
// The fitted means are the estimate; the spread says how much one calibration of that
// many images can be trusted.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "flexvi/calib/mono_calibration.h"

namespace flexvi {

constexpr int kTrueIntrinsicsColumns = 10;  // rms fx fy cx cy k1 k2 p1 p2 k3
const std::array<const char*, kTrueIntrinsicsColumns>& TrueIntrinsicsColumnNames();

struct TrueIntrinsicsOptions {
  int subset_size = 12;       // n images a subset
  int num_subsets = 100;      // m distinct subsets (all combinations when there are fewer)
  uint64_t seed = 1;
  double reject_sigmas = 3.0; // drop runs outside mean +- this many sigmas, refit, repeat
  // Each subset's calibration: by default OpenCV's objective (as the 2014 method and the
  // peers' bootstrap), one thread a run; the runs go in parallel.
  MonoCalibrationOptions calibration = MonoCalibrationOptions::OpenCVCompatible();
  int threads = 0;            // 0: all cores
  // Each subset's solve starts at the calibration of all the views (CalibrateCameraFrom)
  // instead of Zhang's closed form: the same optimum (TrueIntrinsicsRealTest.
  // SubsetsFromTheWholeSetEqualSubsetsFromTheClosedForm), about 2x fewer instructions. Only
  // where the calibration options hold no parameter fixed; else the closed form.
  bool start_from_all_views = true;
  void Check() const;
};

struct ParameterFit {
  double mean = 0;
  double std = 0;             // sample standard deviation of the kept runs
  int outside = 0;            // runs this parameter put outside the band at some round
  double std_of_mean = 0;     // the mean's own std dev: std * sqrt(subset size / all views)
};

struct TrueIntrinsicsResult {
  std::vector<std::vector<int>> subsets;                         // indices into the views
  std::vector<std::array<double, kTrueIntrinsicsColumns>> runs;  // NaN row: a failed run
  std::vector<std::string> failures;                             // "subset i: reason"
  std::vector<char> kept;                                        // per run
  std::array<ParameterFit, kTrueIntrinsicsColumns> fits;
  int runs_kept = 0, runs_dropped = 0, rounds = 0;
  Camera camera;                                                 // the fitted means
  std::string subset_start;                                      // where each subset's solve started
  std::string std_of_mean_method;                                // how std_of_mean is computed
};

// `count` distinct subsets of `size` indices out of [0, total), sorted within each subset;
// every combination (in lexicographic order) when there are at most `count` of them.
// Deterministic for `seed`.
std::vector<std::vector<int>> DrawDistinctSubsets(int total, int size, int count, uint64_t seed);

TrueIntrinsicsResult EstimateTrueIntrinsics(const std::vector<ViewObservations>& views, int width,
                                            int height, const TrueIntrinsicsOptions& options,
                                            const ProgressFn& progress = nullptr);

}  // namespace flexvi
