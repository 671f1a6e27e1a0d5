// cv::calibrateCamera on our views: the reference that tests and benchmarks compare with.
#pragma once

#include <vector>

#include "flexvi/calib/mono_calibration.h"

namespace flexvi {

struct OpenCVCalibration {
  double rms = 0;
  Eigen::Matrix3d camera_matrix = Eigen::Matrix3d::Identity();
  std::vector<double> distortion;
  std::vector<double> std_dev;  // OpenCV's stdDeviationsIntrinsics
  double seconds = 0;           // wall time of cv::calibrateCamera alone
};

// OpenCV flags for the options' model and fixed parameters (CALIB_FIX_PRINCIPAL_POINT, ...).
int OpenCVCalibrationFlags(const MonoCalibrationOptions& options);
OpenCVCalibration CalibrateWithOpenCV(const std::vector<ViewObservations>& views, int width,
                                      int height, int flags);

}  // namespace flexvi
