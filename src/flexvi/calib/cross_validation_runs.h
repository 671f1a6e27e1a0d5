// What the camera and the stereo cross-validations share (calib/cross_validation.h,
// calib/stereo_cross_validation.h): the corners two parts both observed, the noise-only
// runs with their stopping rule, and the ratio of a measure to its noise-only runs.
#pragma once

#include <functional>
#include <vector>

#include <Eigen/Core>

#include "flexvi/calib/cross_validation.h"
#include "flexvi/core/progress.h"

namespace flexvi::cross_validation {

struct Stats {
  double mean = 0, sd = 0;
};
Stats MeanSd(const std::vector<double>& x);

// The corners of parts a and b that lie in cells (of `cell` px) where both have corners,
// evenly thinned to at most max_pixels.
std::vector<Eigen::Vector2d> SharedCorners(const std::vector<ViewObservations>& a,
                                           const std::vector<ViewObservations>& b, int width, int height,
                                           double cell, int max_pixels);

// Noise-only runs of `run_one(r)` (the measures of run r; it throws flexvi::Error when a
// simulated part does not calibrate: that run is left out and counted in *failed): at
// least min_runs, then in blocks of 10 until the standard error of the runs' mean measure
// is below target_relative_se of it, at most max_runs. Runs are solved `threads` at a time
// and their results depend on r alone, so the figures do not depend on the threads.
std::vector<std::vector<double>> NoiseOnlyRuns(const std::function<std::vector<double>(int)>& run_one, int min_runs,
                                               int max_runs, double target_relative_se, int threads,
                                               const ProgressFn& progress, int* failed);

// The checks both options structs share: parts, a part's least size (`unit`: "views" or
// "pairs"), the runs, their target standard error, threads, the cell and pixel counts.
void CheckRunOptions(int parts, int min_per_part, const char* unit, int min_runs, int max_runs,
                     double target_relative_se, int threads, double cell_px, int max_pixels);

// observed_px already set: the noise-only mean and sd of `runs`, the ratio, its standard
// error and the model error.
void FillRatio(const std::vector<double>& runs, CrossValidationPair* p);

}  // namespace flexvi::cross_validation
