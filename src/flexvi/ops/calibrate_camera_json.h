// The one JSON of a camera calibration (ops/calibrate_camera.h): `flexvi calibrate camera
// --json`, Python's CameraCalibration.to_json(), the service's calibration.result, and what
// `flexvi report` draws. Include in .cc files only (nlohmann is heavy).
#pragma once

#include <nlohmann/json.hpp>

#include "flexvi/ops/calibrate_camera.h"

namespace flexvi::ops {

// io/calibration_json.h CameraCalibrationJson with the report's data (report/report.h
// AddCameraReportData: each corner's residual, the projection uncertainty maps, ...).
nlohmann::json ToJson(const CalibrateCameraResult& result);

}  // namespace flexvi::ops
