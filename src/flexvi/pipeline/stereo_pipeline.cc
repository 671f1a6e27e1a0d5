#include "flexvi/pipeline/stereo_pipeline.h"

#include <utility>

#include "flexvi/core/error.h"
#include "flexvi/pipeline/camera_pipeline.h"

namespace flexvi {

void StereoCalibrationChoices::Check() const {
  StdDevMethodNamed(std_dev_method);
  Require(bootstrap_samples >= 10 && bootstrap_samples <= 100000,
          "the number of bootstrap samples must be in 10..100000");
  Require(threads >= 0, "the number of threads must be 0 (all cores) or more");
  Require(!(repeatable && fix_intrinsics),
          "the repeatability-oriented calibration chooses the intrinsics itself: do not also keep them fixed");
}

StereoCalibrationOptions StereoCalibrationChoices::ToOptions() const {
  Check();
  StereoCalibrationOptions o =
      opencv_compatible ? StereoCalibrationOptions::OpenCVCompatible() : StereoCalibrationOptions();
  o.mono.model = rational ? DistortionModel::kRational8 : DistortionModel::kOpenCV5;
  o.fix_intrinsics = fix_intrinsics;
  if (no_metric_scale) o.metric_focal_scale = false;
  o.mono.std_dev_options.method = StdDevMethodNamed(std_dev_method);
  o.mono.std_dev_options.bootstrap_samples = bootstrap_samples;
  o.mono.std_dev_options.seed = seed;
  o.mono.std_dev_options.threads = threads;
  o.Check();
  return o;
}

RepeatableStereoOptions StereoCalibrationChoices::ToRepeatableOptions() const {
  RepeatableStereoOptions ro;
  ro.num_subsets = subsets;
  ro.subset_size = subset_size;
  ro.seed = seed;
  ro.threads = threads;
  ro.stereo = ToOptions();
  ro.Check();
  return ro;
}

StereoCalibrationRun CalibrateStereoFromDetections(const Pattern& pattern, StereoDetections detections,
                                                   const StereoCalibrationChoices& choices,
                                                   const std::optional<FixedStereoCameras>& fixed,
                                                   const ProgressFn& progress) {
  StereoCalibrationRun run;
  run.pattern = pattern;
  run.detections = std::move(detections);
  const StereoDetections& d = run.detections;
  Require(d.pairs.size() >= 3, "the target is found in both images of only " + std::to_string(d.pairs.size()) +
                                   " pairs; stereo calibration needs at least 3");
  StereoCalibrationOptions o = choices.ToOptions();
  o.mono.std_dev_options.progress = progress;
  if (choices.repeatable) {
    RepeatableStereoOptions ro = choices.ToRepeatableOptions();
    ro.stereo = o;
    run.result = CalibrateStereoRepeatable(d.pairs, d.width, d.height, ro).stereo;
  } else {
    Camera left, right;
    if (choices.fix_intrinsics) {
      Require(fixed.has_value(), "keeping the intrinsics needs a left and a right camera");
      RequireCameraFitsImages(fixed->left, d.width, d.height, fixed->left_name);
      RequireCameraFitsImages(fixed->right, d.width, d.height, fixed->right_name);
      left = fixed->left;
      right = fixed->right;
    } else {
      const StereoStartingCameras start = StartingCamerasForStereo(d.pairs, d.width, d.height, o.mono);
      run.pairs_agreeing = start.pairs_agreeing;
      run.pairs_compared = start.pairs_compared;
      left = start.left;
      right = start.right;
    }
    run.result = CalibrateStereo(d.pairs, left, right, o);
  }
  run.rectification = Rectify(run.Rig());
  run.left_coverage = MeasureCoverage(StereoSide(d.pairs, true), d.width, d.height);
  run.right_coverage = MeasureCoverage(StereoSide(d.pairs, false), d.width, d.height);
  return run;
}

}  // namespace flexvi
