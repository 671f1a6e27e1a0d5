// Hand-eye result files: the YAML that `calibrate handeye -o` writes (OpenCV FileStorage,
// X as a 4x4 matrix under its name, T_flange_camera or T_base_camera, with translation,
// quaternion_xyzw, roll-pitch-yaw, unit, method, setup, std devs, precision and warnings),
// its reader, and the JSON object of `--json`.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "flexvi/geometry/rigid3.h"
#include "flexvi/pipeline/handeye_calibration.h"

namespace flexvi {

std::string HandEyeToYaml(const HandEyeCalibration& calibration);
// Every warning of the calibration: the result's, and with outlier elimination the poses it
// left without any kept movement. The YAML's and JSON's `warnings`, printed by the CLI.
std::vector<std::string> HandEyeWarnings(const HandEyeCalibration& calibration);
// One JSON object (indented by one space), as `calibrate handeye --json` prints it; throws
// flexvi::Error for a NaN or infinite number in it (FiniteJsonText).
std::string HandEyeToJson(const HandEyeCalibration& calibration);
// The same object as a JSON value, unchecked (for a caller that adds to it before printing).
nlohmann::json HandEyeJson(const HandEyeCalibration& calibration);

// What a hand-eye YAML file states.
struct HandEyeFile {
  Rigid3 X;
  std::string x_name;  // T_flange_camera (eye-in-hand) or T_base_camera (eye-to-hand)
  std::string unit;
  std::string method;
  std::string setup;   // eye-in-hand | eye-to-hand
};
// Throws flexvi::Error naming the file and the key for a file without a 4x4 rigid X.
HandEyeFile ParseHandEyeYaml(const std::string& text, const std::string& source);
HandEyeFile ReadHandEyeYaml(const std::string& path);

}  // namespace flexvi
