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
// A camera estimated otherwise than by one calibration (the true-intrinsics experiment's
// fitted means), with the pattern, its unit, what produced it (`method`) and standard
// deviations of the intrinsics (fx fy cx cy then distortion) with how they were obtained.
std::string EstimatedCameraToOpenCVYaml(const Camera& camera, const Pattern& pattern, const std::string& method,
                                        const std::vector<double>& std_dev, const std::string& std_dev_method);
// Reads camera_matrix, distortion_coefficients, image_width and image_height from an
// OpenCV YAML/XML file (or M1/D1 of a stereo file). Throws flexvi::Error with the missing
// or bad key: a camera matrix whose last row is not 0 0 1, other than 4, 5 or 8
// distortion coefficients, NaN or inf, sizes outside 1..kMaxImageSide (see
// opencv_storage.h for the limits on the text itself).
Camera ReadOpenCVCamera(const std::string& path);
Camera ParseOpenCVCamera(const std::string& text, const std::string& source);
// Largest image width or height a camera file may state.
constexpr int kMaxImageSide = 100000;
// ROS sensor_msgs/CameraInfo YAML (camera_calibration_parsers' layout) of a single camera:
// identity rectification, P = [K | 0].
std::string CameraToRosCameraInfoYaml(const Camera& camera, const std::string& camera_name);
// The same with a rectification matrix R and a rectified projection matrix P, as given
// (the caller converts P's last column to ROS's metres).
std::string CameraToRosCameraInfoYaml(const Camera& camera, const std::string& camera_name,
                                      const Eigen::Matrix3d& rectification,
                                      const Eigen::Matrix<double, 3, 4>& projection);

}  // namespace flexvi
