// flexvi calibrate camera, for every front end: the request (its options, defined once),
// the run (detection, solve, the checks of the image set, each corner's residual and the
// projection uncertainty maps) and the one JSON of the result (calibrate_camera_json.cc):
// what `flexvi calibrate camera --json` prints, Python's to_json() and the service's stored
// calibration.result.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "flexvi/calib/corner_residuals.h"
#include "flexvi/calib/projection_uncertainty.h"
#include "flexvi/core/progress.h"
#include "flexvi/ops/calibration_options.h"
#include "flexvi/ops/detection.h"
#include "flexvi/ops/option_spec.h"
#include "flexvi/pipeline/camera_pipeline.h"

namespace flexvi::ops {

struct CalibrateCameraRequest {
  std::string images;   // a glob, a folder or a list file (.txt)
  std::string pattern;  // kind:COLSxROWS:SPACING[unit]; no default (a default board would be the wrong scale)
  DetectionRequest detection;
  CameraCalibrationChoices choices;  // its threads are detection.threads
  std::vector<double> uncertainty_distances;  // target unit; besides the boards' median distance and infinity

  template <class V>
  void VisitOptions(V& v) {
    v(Opt("images", "image set: a quoted glob, a folder or a list file (.txt)").Required(), images);
    v(Opt("pattern",
          "required: kind:COLSxROWS:SPACING[unit], e.g. chessboard:9x7:20 (mm by default), "
          "charuco:11x8:20:15:DICT_5X5_100, aprilgrid:6x6:25mm:0.3")
          .Required(),
      pattern);
    v.Group(detection);
    v(Opt("opencv_compatible", "no board bow, no corner rejection: results comparable to cv::calibrateCamera"),
      choices.opencv_compatible);
    VisitCameraModelOptions(v, choices);
    v(Opt("uncertainty_distance",
          "also map the projection uncertainty at these distances from the camera (target unit); the JSON and "
          "report always have the boards' median distance and infinity"),
      uncertainty_distances);
    VisitStdDevOptions(v, choices.std_dev_method, choices.bootstrap_samples, &choices.seed);
  }
  void Check() const;
  // The solver's options (checked), threads from the detection's.
  MonoCalibrationOptions SolverOptions() const;
  ProjectionUncertaintyOptions MapOptions() const;
};

// Everything a front end shows of a camera calibration, computed once.
struct CalibrateCameraResult {
  CameraCalibrationRun run;        // the solve, the views, the skipped images, coverage, mixed cameras
  size_t images = 0;               // images detected
  size_t images_found = 0;         // of them, those that show the target
  CornerResiduals residuals;       // each corner's, under the solved camera
  ProjectionUncertainty uncertainty;
  std::vector<std::string> warnings;  // CameraRunWarnings: the JSON's, stderr's, the report's
};

// Detects the request's images and calibrates. `progress` gets ("detecting", done, total),
// ("calibrating", 0, 1) and ("bootstrap", done, total) and may throw to stop the call;
// `cancelled`, polled by the solver between iterations, stops it too (flexvi::Error).
CalibrateCameraResult Run(const CalibrateCameraRequest& request, const ProgressFn& progress = nullptr,
                          const std::function<bool()>& cancelled = nullptr);

// The same on the given image files and pattern (the request's images and pattern unused):
// the service's files, checked inside its roots, and Python's lists of paths.
CalibrateCameraResult RunOnFiles(const CalibrateCameraRequest& request, const Pattern& pattern,
                                 const std::vector<std::string>& files, const ProgressFn& progress = nullptr,
                                 const std::function<bool()>& cancelled = nullptr);

// From views (point arrays) of `width` x `height` images: the request's options but its
// images and detection (Python's calibrate_camera(object_points=...)).
CalibrateCameraResult RunFromViews(const CalibrateCameraRequest& request, const Pattern& pattern,
                                   std::vector<ViewObservations> views, int width, int height,
                                   const ProgressFn& progress = nullptr);

}  // namespace flexvi::ops
