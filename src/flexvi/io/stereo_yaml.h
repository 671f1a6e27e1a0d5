// Stereo rig files: OpenCV FileStorage YAML with the key names of OpenCV's stereo sample
// (M1 D1 M2 D2 R T E F R1 R2 P1 P2 Q, plus image_width, image_height, rms and the unit).
#pragma once

#include <string>

#include "flexvi/calib/stereo_geometry.h"

namespace flexvi {

std::string StereoToOpenCVYaml(const StereoCalibrationResult& result,
                               const StereoRectification& rectification, const Pattern& pattern);
// Metres in one `unit` of a pattern (um, mm, cm, dm, m, in, ft); throws flexvi::Error
// naming the unit otherwise.
double MetresPerUnit(const std::string& unit);

// One camera of the rig as ROS's stereo pipeline (stereo_image_proc, StereoCameraModel)
// expects its camera_info: K and D of the camera, R its rectification rotation (R1 or R2),
// P its rectified projection (P1 or P2) with the last column in metres, ROS's unit,
// whatever `unit`: the right camera's P(0,3) = Tx = -fx' * baseline [m].
std::string StereoToRosCameraInfoYaml(const StereoRig& rig, const StereoRectification& rectification,
                                      const std::string& unit, bool left_camera, const std::string& camera_name);

// Reads M1 D1 M2 D2 R T and the image size; throws flexvi::Error naming a missing key.
// Each camera is checked as ReadOpenCVCamera checks it; T must be non-zero, R orthonormal.
StereoRig ReadStereoRig(const std::string& path, std::string* unit = nullptr);
StereoRig ParseStereoRig(const std::string& text, const std::string& source, std::string* unit = nullptr);

}  // namespace flexvi
