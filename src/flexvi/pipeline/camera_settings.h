// The settings of `flexvi calibrate camera`, named as its options, and their mapping onto
// the solver's MonoCalibrationOptions: one implementation for the command line and the
// service (`calibrate` with kind camera), so that the same settings give the same solve.
#pragma once

#include <cstdint>
#include <string>

#include "flexvi/calib/mono_calibration.h"

namespace flexvi {

struct CameraCalibrationSettings {
  bool opencv_compatible = false;    // --opencv-compatible: OpenCV's settings (no bow, no rejection)
  bool rational = false;             // --rational: k4..k6
  bool fix_principal_point = false;  // --fix-principal-point
  bool fix_aspect_ratio = false;     // --fix-aspect-ratio
  bool zero_tangential = false;      // --zero-tangential
  bool fix_k3 = false;               // --fix-k3
  bool no_board_warp = false;        // --no-board-warp (ignored with opencv_compatible)
  double outlier_sigmas = MonoCalibrationOptions().outlier_sigmas;  // ignored with opencv_compatible
  std::string std_dev_method = "bootstrap";                         // bootstrap | covariance
  int bootstrap_samples = StdDevOptions().bootstrap_samples;
  uint64_t seed = StdDevOptions().seed;
  int threads = 0;                   // bootstrap threads; 0: all cores
  // The solver's options. Throws flexvi::Error for an unknown std_dev_method or values
  // MonoCalibrationOptions::Check refuses.
  MonoCalibrationOptions ToOptions() const;
};

}  // namespace flexvi
