// A stereo calibration from detected pairs, as the command line, the Python module and the
// service run it: the options named as `flexvi calibrate stereo`'s, the starting cameras
// (or the kept ones, or the repeatability-oriented choice), the joint solve, the
// rectification and each camera's coverage of its image.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "flexvi/calib/image_set_checks.h"
#include "flexvi/calib/stereo_geometry.h"
#include "flexvi/calib/stereo_calibration.h"
#include "flexvi/experiments/stereo_repeatability.h"
#include "flexvi/pipeline/image_sets.h"

namespace flexvi {

struct StereoCalibrationChoices {
  bool opencv_compatible = false;  // cv::stereoCalibrate's problem (no bow, no rejection)
  bool rational = false;           // the 8-coefficient rational model, else OpenCV's 5
  bool fix_intrinsics = false;     // keep the given cameras' intrinsics
  bool no_metric_scale = false;    // keep the reprojection optimum's focal lengths
  bool repeatable = false;         // intrinsics from the best-RMS of `subsets` random subsets
  int subsets = RepeatableStereoOptions().num_subsets;        // with repeatable
  int subset_size = RepeatableStereoOptions().subset_size;    // pairs per subset
  uint64_t seed = 1;                                          // bootstrap and subsets
  std::string std_dev_method = "bootstrap";                   // "bootstrap" or "covariance"
  int bootstrap_samples = StdDevOptions().bootstrap_samples;  // 10..100000
  int threads = 0;                                            // 0: all cores
  void Check() const;
  // Checked; the solver's options (the repeatable subsets' ones in RepeatableOptions()).
  StereoCalibrationOptions ToOptions() const;
  RepeatableStereoOptions ToRepeatableOptions() const;
};

struct StereoCalibrationRun {
  Pattern pattern;
  StereoDetections detections;
  StereoCalibrationResult result;
  StereoRectification rectification;
  ImageCoverage left_coverage, right_coverage;
  // The starting cameras' agreement on the cameras' relative pose (0 of 0 when the
  // intrinsics were kept or chosen by the repeatable method).
  size_t pairs_agreeing = 0, pairs_compared = 0;
  StereoRig Rig() const { return {result.left, result.right, result.T_right_left}; }
};

// Calibrates the rig on `detections`' pairs. `fixed` holds the cameras kept with
// choices.fix_intrinsics (their files' names for messages in `fixed_names`). `progress`
// gets the bootstrap's resamples. Throws flexvi::Error with fewer than 3 pairs, kept cameras
// missing or of another image size, and as CalibrateStereo.
struct FixedStereoCameras {
  Camera left, right;
  std::string left_name = "the left camera", right_name = "the right camera";
};
StereoCalibrationRun CalibrateStereoFromDetections(const Pattern& pattern, StereoDetections detections,
                                                   const StereoCalibrationChoices& choices,
                                                   const std::optional<FixedStereoCameras>& fixed = std::nullopt,
                                                   const ProgressFn& progress = nullptr);

}  // namespace flexvi
