#include "flexvi/pipeline/camera_settings.h"

#include "flexvi/core/error.h"

namespace flexvi {

MonoCalibrationOptions CameraCalibrationSettings::ToOptions() const {
  Require(std_dev_method == "bootstrap" || std_dev_method == "covariance",
          "the std dev method must be bootstrap or covariance, not '" + std_dev_method.substr(0, 40) + "'");
  MonoCalibrationOptions o = opencv_compatible ? MonoCalibrationOptions::OpenCVCompatible() : MonoCalibrationOptions();
  if (!opencv_compatible) {
    o.outlier_sigmas = outlier_sigmas;
    o.estimate_board_warp = !no_board_warp;
  }
  o.model = rational ? DistortionModel::kRational8 : DistortionModel::kOpenCV5;
  o.fix_principal_point = fix_principal_point;
  o.fix_aspect_ratio = fix_aspect_ratio;
  o.zero_tangential = zero_tangential;
  o.fix_k3 = fix_k3;
  o.std_dev_options.method = std_dev_method == "covariance" ? StdDevMethod::kCovariance : StdDevMethod::kBootstrap;
  o.std_dev_options.bootstrap_samples = bootstrap_samples;
  o.std_dev_options.seed = seed;
  o.std_dev_options.threads = threads;
  o.Check();
  return o;
}

}  // namespace flexvi
