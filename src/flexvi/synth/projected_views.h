// Synthetic correspondences without rendering: a target's points projected exactly
// through a known camera from random poses, plus Gaussian pixel noise.
#pragma once

#include <cstdint>
#include <vector>

#include "flexvi/calib/mono_calibration.h"
#include "flexvi/synth/render.h"

namespace flexvi {

// `count` views from RandomTargetPoses(camera, pattern, count, seed, poses), with noise of
// `noise_px` (per coordinate) drawn from a generator seeded with `seed`.
std::vector<ViewObservations> ProjectedViews(const Camera& camera, const Pattern& pattern, int count,
                                             double noise_px, uint64_t seed,
                                             const PoseSamplingOptions& poses = {});

}  // namespace flexvi
