// The option groups calibrations share, defined once: the camera model's (calibrate camera,
// validate camera) and the std dev's (camera, stereo, the experiments). Each front end visits
// them through a Request (option_spec.h); the command line's AddCameraModelFlags and
// AddStdDevOptions bind the same lists.
#pragma once

#include <cstdint>
#include <string>

#include "flexvi/ops/option_spec.h"
#include "flexvi/pipeline/camera_pipeline.h"

namespace flexvi::ops {

// --rational, --fix-principal-point, --fix-aspect-ratio, --zero-tangential, --fix-k3,
// --no-board-warp, --outlier-sigmas of CameraCalibrationChoices (--opencv-compatible is each
// command's own: its help differs).
template <class V>
void VisitCameraModelOptions(V& v, CameraCalibrationChoices& c) {
  v(Opt("rational", "rational distortion model (k1..k6, p1, p2)"), c.rational);
  v(Opt("fix_principal_point", "keep cx, cy at the image centre"), c.fix_principal_point);
  v(Opt("fix_aspect_ratio", "keep fx / fy = 1"), c.fix_aspect_ratio);
  v(Opt("zero_tangential", "p1 = p2 = 0"), c.zero_tangential);
  v(Opt("fix_k3", "k3 = 0"), c.fix_k3);
  v(Opt("no_board_warp", "assume a flat target"), c.no_board_warp);
  v(Opt("outlier_sigmas", "reject corners beyond this many sigmas (0: never)").Range(0, 1e6), c.outlier_sigmas);
}

// --std-dev-method, --bootstrap-samples, and --seed unless `seed` is null (docs/uncertainty.md).
template <class V>
void VisitStdDevOptions(V& v, std::string& method, int& samples, uint64_t* seed) {
  v(Opt("std_dev_method",
        "how std_dev is computed: bootstrap (over views/pairs, the default: confirmed on held-out images) or "
        "covariance (independent corner noise; 2-5x too small on real images)")
        .Choices({"bootstrap", "covariance"}),
    method);
  v(Opt("bootstrap_samples", "bootstrap resamples").Range(10, 100000), samples);
  if (seed) v(Opt("seed", "bootstrap seed: the same seed gives the same std devs"), *seed);
}

}  // namespace flexvi::ops
