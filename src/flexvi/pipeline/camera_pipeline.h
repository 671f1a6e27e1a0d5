// A camera calibration from detections or point arrays, as the command line, the Python
// module and the service run it: the options named as the command line's, the solve,
// and the checks of the image set that come with every result (coverage, mixed cameras).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "flexvi/calib/image_set_checks.h"
#include "flexvi/calib/mono_calibration.h"
#include "flexvi/target/detect.h"

namespace flexvi {

// The choices a user makes, named as `flexvi calibrate camera`'s options: one mapping onto
// MonoCalibrationOptions for every caller.
struct CameraCalibrationChoices {
  bool opencv_compatible = false;    // cv::calibrateCamera's problem (no bow, no rejection)
  bool rational = false;             // the 8-coefficient rational model, else OpenCV's 5
  bool fix_principal_point = false;  // cx, cy at the image centre
  bool fix_aspect_ratio = false;     // fx = fy
  bool zero_tangential = false;      // p1 = p2 = 0
  bool fix_k3 = false;               // k3 = 0
  bool no_board_warp = false;        // a flat target (no bow estimated)
  double outlier_sigmas = MonoCalibrationOptions().outlier_sigmas;  // corner rejection, sigmas
  std::string std_dev_method = "bootstrap";  // "bootstrap" or "covariance"
  int bootstrap_samples = StdDevOptions().bootstrap_samples;  // 10..100000
  uint64_t seed = StdDevOptions().seed;                      // of the bootstrap
  int threads = 0;                                           // 0: all cores
  void Check() const;
  // Checked; the solver's options.
  MonoCalibrationOptions ToOptions() const;
};

// StdDevMethod of "bootstrap" / "covariance"; throws flexvi::Error for another name.
StdDevMethod StdDevMethodNamed(const std::string& name);

struct CameraCalibrationRun {
  Pattern pattern;
  std::vector<ViewObservations> views;                        // the views solved
  std::vector<std::pair<std::string, std::string>> skipped;   // (file, reason): no target
  MonoCalibrationResult result;
  ImageCoverage coverage;   // of the image by the corners used
  MixedCamerasCheck mixed;  // images of two cameras in one set?
};

// Calibrates from the found detections (the others go to `skipped`). Throws flexvi::Error
// when no image shows the target, for images of different sizes, and as CalibrateCamera.
CameraCalibrationRun CalibrateCameraFromDetections(const Pattern& pattern, const std::vector<Detection>& detections,
                                                   const MonoCalibrationOptions& options);
// Calibrates from views (point arrays) of `width` x `height` images.
CameraCalibrationRun CalibrateCameraFromViews(const Pattern& pattern, std::vector<ViewObservations> views, int width,
                                              int height, const MonoCalibrationOptions& options);

}  // namespace flexvi
