// `flexvi experiment true-intrinsics` as the command line and the Python module run it:
// the subsets' distribution fit (experiments/true_intrinsics.h), the calibration on all
// images beside it (with the default model too when the runs use OpenCV's flat one), and
// the spread against the subset size when asked.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "flexvi/calib/mono_calibration.h"
#include "flexvi/core/progress.h"
#include "flexvi/experiments/true_intrinsics.h"
#include "flexvi/target/pattern.h"

namespace flexvi {

struct TrueIntrinsicsChoices {
  int runs = 100;          // m distinct subsets, 2..1000000
  int size = 12;           // n images a subset, >= 3
  std::vector<int> sizes;  // also the spread at these subset sizes (each >= 3); empty: none
  uint64_t seed = 1;       // of the subsets
  bool full_model = false; // each run with calibrate camera's default model, else OpenCV's flat one
  int threads = 0;         // 0: all cores
  void Check() const;
  TrueIntrinsicsOptions ToOptions() const;  // checked
  std::string ModelName() const;            // the runs' model, in words
};

// Parses "8,12,20" into sizes; throws flexvi::Error naming `text` otherwise.
std::vector<int> ParseSubsetSizes(const std::string& text);

struct SubsetSizeSpread {
  int size = 0;
  int runs_kept = 0;
  std::array<double, kTrueIntrinsicsColumns> std{};  // per TrueIntrinsicsColumnNames()
};

struct TrueIntrinsicsExperiment {
  Pattern pattern;
  TrueIntrinsicsChoices choices;
  size_t views = 0;
  TrueIntrinsicsResult result;
  MonoCalibrationResult all_images;                  // the runs' model, with its std devs
  std::optional<MonoCalibrationResult> default_all;  // the default model (when the runs' is flat)
  std::vector<SubsetSizeSpread> spread;              // per choices.sizes
};

// `progress` gets ("subset calibrations", done, total) and ("subset size N", done, total).
TrueIntrinsicsExperiment RunTrueIntrinsicsExperiment(const Pattern& pattern, const std::vector<ViewObservations>& views,
                                                     int width, int height, const TrueIntrinsicsChoices& choices,
                                                     const ProgressFn& progress = nullptr);

}  // namespace flexvi
