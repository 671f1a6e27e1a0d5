#include "flexvi/pipeline/camera_pipeline.h"

#include "flexvi/core/error.h"

namespace flexvi {

void CameraCalibrationChoices::Check() const {
  StdDevMethodNamed(std_dev_method);
  Require(bootstrap_samples >= 10 && bootstrap_samples <= 100000,
          "the number of bootstrap samples must be in 10..100000");
  Require(threads >= 0, "the number of threads must be 0 (all cores) or more");
}

StdDevMethod StdDevMethodNamed(const std::string& name) {
  if (name == "bootstrap") return StdDevMethod::kBootstrap;
  if (name == "covariance") return StdDevMethod::kCovariance;
  throw Error("unknown std dev method '" + name + "': use bootstrap or covariance");
}

MonoCalibrationOptions CameraCalibrationChoices::ToOptions() const {
  Check();
  MonoCalibrationOptions o =
      opencv_compatible ? MonoCalibrationOptions::OpenCVCompatible() : MonoCalibrationOptions();
  if (!opencv_compatible) {
    o.outlier_sigmas = outlier_sigmas;
    o.estimate_board_warp = !no_board_warp;
  }
  o.model = rational ? DistortionModel::kRational8 : DistortionModel::kOpenCV5;
  o.fix_principal_point = fix_principal_point;
  o.fix_aspect_ratio = fix_aspect_ratio;
  o.zero_tangential = zero_tangential;
  o.fix_k3 = fix_k3;
  o.std_dev_options.method = StdDevMethodNamed(std_dev_method);
  o.std_dev_options.bootstrap_samples = bootstrap_samples;
  o.std_dev_options.seed = seed;
  o.std_dev_options.threads = threads;
  o.Check();
  return o;
}

CameraCalibrationRun CalibrateCameraFromDetections(const Pattern& pattern, const std::vector<Detection>& detections,
                                                   const MonoCalibrationOptions& options) {
  Require(!detections.empty(), "no images to calibrate from");
  std::vector<std::pair<std::string, std::string>> skipped;
  std::vector<ViewObservations> views = ViewsFromDetections(pattern, detections, &skipped);
  CameraCalibrationRun run =
      CalibrateCameraFromViews(pattern, std::move(views), detections.front().width, detections.front().height, options);
  run.skipped = std::move(skipped);
  return run;
}

CameraCalibrationRun CalibrateCameraFromViews(const Pattern& pattern, std::vector<ViewObservations> views, int width,
                                              int height, const MonoCalibrationOptions& options) {
  CameraCalibrationRun run;
  run.pattern = pattern;
  run.views = std::move(views);
  run.result = CalibrateCamera(run.views, width, height, options);
  run.coverage = MeasureCoverage(run.views, width, height);
  run.mixed = CheckMixedCameras(run.views, width, height, run.result, options);
  return run;
}

}  // namespace flexvi
