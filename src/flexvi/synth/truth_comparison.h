#pragma once
// A calibration of a rendered set (WriteSyntheticCameraSet) against the truth it was
// rendered from: what `flexvi demo` prints. Errors in units of the reported std devs, beside
// the same calibration on the true corners plus independent noise of the detector's size
// (what the std devs promise when their assumption holds), the projection difference over
// the image, and whether the rejected corners were the detector's own tail.
#include <array>
#include <vector>

#include "flexvi/calib/mono_calibration.h"
#include "flexvi/synth/render.h"

namespace flexvi {

struct TruthComparison {
  double detection_rms_px = 0;           // detected corners against the rendered truth
  int corners = 0;                       // compared
  MonoCalibrationResult on_true_corners;  // the true corners plus noise of detection_rms_px
  std::array<double, 9> z{};              // (recovered - true) / std dev, fx .. k3
  std::array<double, 9> z_on_true_corners{};
  int beyond_3_sigma = 0, beyond_3_sigma_on_true_corners = 0;  // of the 9
  int worst = 0;                         // index of the largest |z|
  // How far the recovered camera puts the true camera's rays over the image (a 32 px grid).
  double projection_mean_px = 0, projection_max_px = 0;
  // The rejected corners' distances from the truth, and how many corners independent noise
  // of detection_rms_px would put at least that far (present when any was rejected).
  double rejected_min_error_px = 0, rejected_max_error_px = 0, rejected_expected_by_noise = 0;
};

// `views` are the detections of the set rendered with `truth`, `pattern` and `options`
// (file names img_NNN.png, as written), `result` their calibration (default options).
// Throws flexvi::Error when a view's file name does not name a rendered image.
TruthComparison CompareWithTruth(const Camera& truth, const Pattern& pattern, const SynthSetOptions& options,
                                 const std::vector<ViewObservations>& views, const MonoCalibrationResult& result);

}  // namespace flexvi
