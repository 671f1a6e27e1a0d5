// Synthetic correspondences without rendering: a target's points projected exactly
// through a known camera from random poses, plus Gaussian pixel noise.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "flexvi/calib/mono_calibration.h"
#include "flexvi/synth/render.h"

namespace flexvi {

// `count` views from RandomTargetPoses(camera, pattern, count, seed, poses), with noise of
// `noise_px` (per coordinate) drawn from a generator seeded with `seed`.
std::vector<ViewObservations> ProjectedViews(const Camera& camera, const Pattern& pattern, int count,
                                             double noise_px, uint64_t seed,
                                             const PoseSamplingOptions& poses = {});

// The detection of all of `pattern`'s points a perfect detector would give in `camera`'s
// image of the target at `T_camera_target`, plus Gaussian noise of `noise_px` (per
// coordinate) drawn from `rng`; named `file`.
Detection ProjectedDetection(const Camera& camera, const Pattern& pattern, const Rigid3& T_camera_target,
                             double noise_px, std::mt19937_64* rng, const std::string& file);

}  // namespace flexvi
