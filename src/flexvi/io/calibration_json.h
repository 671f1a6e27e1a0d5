// The JSON of camera and stereo calibrations: what `flexvi calibrate camera|stereo --json`
// prints, the Python results' to_json() return, and the reports are drawn from.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "flexvi/calib/image_set_checks.h"
#include "flexvi/calib/stereo_calibration.h"
#include "flexvi/pipeline/camera_pipeline.h"
#include "flexvi/pipeline/stereo_pipeline.h"

namespace flexvi {

// The corners' coverage of the image.
nlohmann::json CoverageJson(const ImageCoverage& c);
// The metric depth step's cross-validation evidence; null when not cross-validated.
nlohmann::json MetricCrossValidationJson(const MetricCrossValidation& cv);
// std_dev_method, std_dev, std_dev_covariance, the rig's std devs, convergence and warnings
// of a stereo result.
nlohmann::json StereoStdDevJson(const StereoCalibrationResult& r);

// Every warning of a result in one list: the JSON's top-level `warnings`, what the CLI
// prints on stderr and the report's Summary lists. A camera's: the solver's (std devs,
// convergence), the corners' coverage of the image and the mixed-cameras check's.
std::vector<std::string> CameraRunWarnings(const CameraCalibrationRun& run);
// A stereo rig's: the solver's, then each camera's coverage ("left camera: ...").
std::vector<std::string> StereoRunWarnings(const StereoCalibrationRun& run);

// A camera calibration: intrinsics, std devs, views used and rejected, rejected corners,
// board warp, coverage and the mixed-cameras check.
nlohmann::json CameraCalibrationJson(const CameraCalibrationRun& run);
// A stereo calibration: M1 D1 M2 D2 R T E F (OpenCV's names), std devs, pairs with their
// errors and reasons, the metric depth step, coverage of both images.
nlohmann::json StereoCalibrationJson(const StereoCalibrationRun& run);

}  // namespace flexvi
