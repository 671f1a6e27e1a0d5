// Cross-validation of a camera calibration against a noise-only reference (issue 26).
//
// The views are split into parts, each part calibrated alone, and every pair of parts
// compared by the projection difference at the corners both observed, after the best
// rotation (calib/compare_calibrations.h, as `flexvi compare`). Two calibrations from
// different views never agree exactly: corner noise alone moves them apart. How far it
// moves them depends on the geometry (views, board poses, coverage) and the noise level,
// so the reference is a simulation of exactly that: every corner of each part's views
// projected through the calibration of all the views (one camera and bow for all parts,
// each view's fitted pose), perturbed by Gaussian noise at the part's fitted residual
// level, recalibrated and compared the same way, over many runs. (Each part's own camera
// as the truth would carry the observed difference into the reference: docs/validation.md.)
// Were the model right, the observed difference would be one more draw of the noise-only
// one (ratio 1); a model that does not fit (lens, board shape, biased corners) fits each
// part's views differently, and the parts disagree by more.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "flexvi/calib/compare_calibrations.h"
#include "flexvi/calib/mono_calibration.h"
#include "flexvi/core/progress.h"

namespace flexvi {

enum class ViewSplit {
  kCaptureOrder,  // contiguous blocks of the views as given (sorted file order)
  kInterleaved,   // view i to part i mod K
};

struct CrossValidationOptions {
  ViewSplit split = ViewSplit::kCaptureOrder;
  int parts = 2;                 // K: the views are split into this many parts
  int min_views_per_part = 4;    // a part needs this many views to calibrate
  // Each part's calibration (the observed ones and the noise-only ones alike); std devs
  // are not computed (the comparison needs none).
  MonoCalibrationOptions calibration;
  // Noise-only runs: at least min_runs, then until the standard error of the mean
  // noise-only difference is below target_relative_se of it, at most max_runs.
  int min_runs = 20;
  int max_runs = 200;
  double target_relative_se = 0.05;
  uint64_t seed = 1;             // of the noise: same seed, same figures
  int threads = 0;               // runs solved in parallel; 0: all cores
  // Cells of this size (px) over the image: a pixel is compared where both parts have a
  // corner in its cell ("the corners both observed").
  double cell_px = 0;            // 0: the image width / 40 (the compare grid's spacing)
  // Corners compared a pair at most (evenly thinned beyond): the mean settles long before,
  // and every noise-only run compares every pair again.
  int max_pixels = 3000;
  // The comparison (its fit radius and rotation fit; grid_columns is not used).
  CameraCompareOptions compare;
  // ("noise-only runs", done, total) as noise-only runs complete, from the caller's
  // thread; may be empty.
  ProgressFn progress;
  void Check() const;
};

// One pair of parts (or, for the result itself, the mean over the pairs).
struct CrossValidationPair {
  int part_a = -1, part_b = -1;   // -1 for the mean over all pairs
  int pixels = 0;                 // corners compared
  double observed_px = 0;         // mean projection difference of the real calibrations
  double noise_only_px = 0;       // mean over the runs of the simulated ones
  double noise_only_sd_px = 0;    // the runs' standard deviation
  double ratio = 0;               // observed / noise-only
  // Standard error of the ratio (delta method): the observed difference's own scatter (one
  // draw, estimated by the runs' sd) and the runs' mean's standard error.
  double ratio_se = 0;
  double model_error_px = 0;      // sqrt(max(0, observed^2 - noise_only^2))
};

struct CrossValidationPart {
  std::vector<int> views;         // indices into the views given
  double rms_px = 0;              // the part's fitted residual RMS
  double noise_sigma_px = 0;      // per-axis sigma of the simulation (dof-corrected)
  MonoCalibrationResult result;   // the part's calibration
};

struct CrossValidationResult {
  std::vector<CrossValidationPart> parts;
  std::vector<CrossValidationPair> pairs;   // (0,1), (0,2), .. (K-2,K-1)
  CrossValidationPair overall;              // the pairs' means
  int runs = 0;                             // noise-only runs made
  int failed_runs = 0;                      // runs a part's recalibration failed (left out)
  double noise_only_relative_se = 0;        // of the overall mean noise-only difference
  std::string verdict;                      // in words
};

// The parts' view indices for `views` views (each part sorted). Throws flexvi::Error when a
// part would have fewer than min_views_per_part views (`pairs`: the message counts stereo
// pairs).
std::vector<std::vector<int>> SplitViews(int views, const CrossValidationOptions& options, bool pairs = false);

// Throws flexvi::Error for too few views per part, and as CalibrateCamera for a part that
// does not calibrate.
CrossValidationResult CrossValidateCamera(const std::vector<ViewObservations>& views, int width, int height,
                                          const CrossValidationOptions& options);

// The verdict sentence of a ratio, its standard error and the model error.
std::string CrossValidationVerdict(const CrossValidationPair& overall);

}  // namespace flexvi
