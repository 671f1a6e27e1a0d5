// Cross-validation of a stereo calibration against a noise-only reference (issue 26; the
// camera's is calib/cross_validation.h, whose reasoning this follows).
//
// The pairs are split into parts, each part's rig calibrated alone (each camera from the
// part's views, then the joint solve), and every two parts compared three ways: each
// camera's projection difference at the corners both parts observed after the best
// rotation (as `flexvi compare`), and the rig's: where the right camera sees the point at
// a left pixel's ray at the boards' median distance (each left corner both observed), under
// one part's rig against the other's. The noise-only reference simulates exactly that
// geometry without model error: the corners of every pair a part's rig used (its pair gate
// drops boards that moved between the exposures) projected through the rig of all pairs
// (one rig, bow and each pair's board pose), perturbed by each part's fitted residual level
// per camera, recalibrated and compared the same way over many runs.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "flexvi/calib/cross_validation.h"
#include "flexvi/calib/stereo_calibration.h"
#include "flexvi/core/progress.h"

namespace flexvi {

struct StereoCrossValidationOptions {
  ViewSplit split = ViewSplit::kCaptureOrder;
  int parts = 2;
  int min_pairs_per_part = 5;   // a part needs this many pairs to calibrate a rig
  // Each part's calibration, observed and noise-only alike. Std devs are not computed and
  // the metric depth step is not taken (the comparison needs neither, and the step's own
  // cross-validation would multiply the time by its folds).
  StereoCalibrationOptions calibration;
  int min_runs = 20, max_runs = 200;  // noise-only runs (as CrossValidationOptions)
  double target_relative_se = 0.05;
  uint64_t seed = 1;
  int threads = 0;
  double cell_px = 0;           // 0: the image width / 40
  int max_pixels = 3000;
  // The rig's comparison depth (target unit); 0: the median distance of the boards from
  // the left camera in the calibration of all pairs.
  double transfer_depth = 0;
  CameraCompareOptions compare;
  ProgressFn progress;  // ("noise-only runs", done, at most)
  void Check() const;
};

// One pair of parts (or the mean over the pairs): each camera's difference and the rig's.
struct StereoCrossValidationPair {
  int part_a = -1, part_b = -1;
  CrossValidationPair left, right, rig;
};

struct StereoCrossValidationPart {
  std::vector<int> pairs;             // indices into the pairs given
  double left_sigma_px = 0, right_sigma_px = 0;  // simulated corner noise a coordinate
  StereoCalibrationResult result;
};

struct StereoCrossValidationResult {
  std::vector<StereoCrossValidationPart> parts;
  std::vector<StereoCrossValidationPair> pairs;
  StereoCrossValidationPair overall;
  double transfer_depth = 0;          // the rig comparison's depth used (target unit)
  int runs = 0, failed_runs = 0;
  double noise_only_relative_se = 0;  // of the overall mean of the three measures
  std::string verdict;
};

// Throws flexvi::Error for too few pairs a part, and as CalibrateStereo for a part that does
// not calibrate.
StereoCrossValidationResult CrossValidateStereo(const std::vector<StereoPairObservations>& pairs, int width,
                                                int height, const StereoCrossValidationOptions& options);

}  // namespace flexvi
