// cv::calibrateCamera and cv::stereoCalibrate on our views: the reference that tests and benchmarks compare with.
#pragma once

#include <vector>

#include "flexvi/calib/mono_calibration.h"
#include "flexvi/calib/stereo_geometry.h"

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

// OpenCV's stereo pipeline: cv::calibrateCamera on each camera, then cv::stereoCalibrate
// with those intrinsics fixed (CALIB_FIX_INTRINSIC) or refined (CALIB_USE_INTRINSIC_GUESS).
struct OpenCVStereoCalibration {
  Camera left_start, right_start;  // each camera's own calibration
  StereoRig rig;
  double rms = 0;
};
OpenCVStereoCalibration StereoCalibrateWithOpenCV(const std::vector<StereoPairObservations>& pairs,
                                                  int width, int height, bool refine_intrinsics);

}  // namespace flexvi
