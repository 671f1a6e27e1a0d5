// Repeatability-oriented stereo calibration (the 2014 method): from m random subsets of n
// pairs, calibrate the first camera on each and keep the subset with the smallest RMS;
// calibrate the second camera on the same subset; then the rig with those intrinsics
// held fixed. The experiment repeats it with different seeds and compares the spread of
// F (F33 = 1), R and T with plain stereo calibrations on random subsets of the same size.
// Pair rejection (non-simultaneous pairs) applies in both, so such pairs do not decide
// the outcome.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "flexvi/calib/stereo_calibration.h"

namespace flexvi {

struct RepeatableStereoOptions {
  int num_subsets = 50;    // m
  int subset_size = 20;    // n pairs
  uint64_t seed = 1;
  StereoCalibrationOptions stereo;  // pair gate etc.; the intrinsics are fixed by the method
  int threads = 0;
  void Check() const;
};

struct RepeatableStereoResult {
  StereoCalibrationResult stereo;
  std::vector<int> subset;       // pairs used (indices into the input)
  double left_rms_px = 0;        // the chosen subset's left RMS (the smallest)
};

RepeatableStereoResult CalibrateStereoRepeatable(const std::vector<StereoPairObservations>& pairs, int width,
                                                 int height, const RepeatableStereoOptions& options);

// One run's numbers: F (row-major, F33 = 1), R (row-major), T.
struct RigSample {
  std::array<double, 9> F{}, R{};
  std::array<double, 3> T{};
};

struct StereoRepeatabilityResult {
  std::vector<RigSample> repeatable, plain;
  std::array<double, 9> F_variance_repeatable{}, F_variance_plain{};
  std::array<double, 9> R_variance_repeatable{}, R_variance_plain{};
  std::array<double, 3> T_variance_repeatable{}, T_variance_plain{};
};

// `runs` repetitions with seeds seed, seed + 1, ...; plain runs calibrate both cameras and
// the rig jointly on one random subset of the same size.
StereoRepeatabilityResult StereoRepeatabilityExperiment(const std::vector<StereoPairObservations>& pairs, int width,
                                                        int height, int runs, const RepeatableStereoOptions& options);

}  // namespace flexvi
