// Camera files: OpenCV FileStorage YAML with the key names of OpenCV's calibration sample
// (image_width, image_height, camera_matrix, distortion_coefficients,
// avg_reprojection_error, ...), readable by cv::FileStorage; and ROS camera_info YAML.
// Every file is written atomically.
#pragma once

#include <string>
#include <vector>

#include "flexvi/calib/mono_calibration.h"
#include "flexvi/camera/camera.h"
#include "flexvi/target/pattern.h"

namespace flexvi {

// The OpenCV YAML text of a calibration (camera, RMS, per-view errors, std devs, the
// pattern with its unit).
std::string CameraCalibrationToOpenCVYaml(const MonoCalibrationResult& result, const Pattern& pattern);
// A bare camera (e.g. the ground truth of a synthetic set).
std::string CameraToOpenCVYaml(const Camera& camera);
// Reads camera_matrix, distortion_coefficients, image_width and image_height from an
// OpenCV YAML/XML file. Throws flexvi::Error with the missing key.
Camera ReadOpenCVCamera(const std::string& path);
// ROS sensor_msgs/CameraInfo YAML (camera_calibration_parsers' layout).
std::string CameraToRosCameraInfoYaml(const Camera& camera, const std::string& camera_name);

}  // namespace flexvi
