// Stereo rig files: OpenCV FileStorage YAML with the key names of OpenCV's stereo sample
// (M1 D1 M2 D2 R T E F R1 R2 P1 P2 Q, plus image_width, image_height, rms and the unit).
#pragma once

#include <string>

#include "flexvi/calib/stereo_geometry.h"

namespace flexvi {

std::string StereoToOpenCVYaml(const StereoCalibrationResult& result,
                               const StereoRectification& rectification, const Pattern& pattern);
// Reads M1 D1 M2 D2 R T and the image size; throws flexvi::Error naming a missing key.
StereoRig ReadStereoRig(const std::string& path, std::string* unit = nullptr);

}  // namespace flexvi
