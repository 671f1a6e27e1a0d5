// flexvi calibrate stereo's options, defined once for the command line and the service
// (the image pairs, the kept cameras and the detection options are read beside them: the
// command line's StereoImageArgs, the service's request fields). Its Run, Result and one
// JSON are still the pipeline's (pipeline/stereo_pipeline.h, io/calibration_json.h).
#pragma once

#include <string>
#include <vector>

#include "flexvi/ops/calibration_options.h"
#include "flexvi/ops/option_spec.h"
#include "flexvi/pipeline/stereo_pipeline.h"

namespace flexvi::ops {

struct CalibrateStereoRequest {
  StereoCalibrationChoices choices;           // its threads are the detection's
  std::vector<double> uncertainty_distances;  // target unit; besides the boards' median distance and infinity

  template <class V>
  void VisitOptions(V& v) {
    v(Opt("fix_intrinsics", "keep the intrinsics of --left-camera/--right-camera"), choices.fix_intrinsics);
    v(Opt("opencv_compatible", "no bow, no corner or pair rejection: cv::stereoCalibrate's problem"),
      choices.opencv_compatible);
    v(Opt("rational", "rational distortion model"), choices.rational);
    v(Opt("no_metric_scale", "keep the reprojection optimum's focal lengths (no metric depth step)"),
      choices.no_metric_scale);
    v(Opt("repeatable", "repeatability-oriented: intrinsics from the best-RMS subset of --subsets random subsets"),
      choices.repeatable);
    v(Opt("subsets", "with --repeatable: subsets drawn (m)").Range(1, 100000), choices.subsets);
    v(Opt("subset_size", "with --repeatable: pairs per subset (n)").Range(1, 100000), choices.subset_size);
    v(Opt("seed", "random seed of the bootstrap and of --repeatable's subsets"), choices.seed);
    // The service's stereo result has no uncertainty maps yet (the report's data): the
    // command line's alone.
    v(Opt("uncertainty_distance",
          "also map each camera's projection uncertainty at these distances from it (target unit); the JSON and "
          "report always have the boards' median distance and infinity")
          .CommandLineOnly(),
      uncertainty_distances);
    VisitStdDevOptions(v, choices.std_dev_method, choices.bootstrap_samples, nullptr);
  }
};

}  // namespace flexvi::ops
