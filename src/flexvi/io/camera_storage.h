#pragma once
// Inside io/ (not installed): the camera pieces of OpenCV FileStorage files that the camera
// and the stereo files share.
#include <string>

#include <opencv2/core/persistence.hpp>

#include "flexvi/calib/mono_calibration.h"
#include "flexvi/camera/camera.h"

namespace flexvi {

// Writes `key` as a map from the first `count` intrinsics' names to their standard
// deviations, or to the reason there is none ("fixed", "not determined by the data",
// "not computed"): never a 0 that was not computed.
void WriteIntrinsicsStdDev(cv::FileStorage& fs, const std::string& key, const IntrinsicsStdDev& sd, int count);
// The camera under keys `k_key` (3x3) and `d_key` of an opened file.
Camera CameraFromStorage(const cv::FileStorage& fs, const std::string& k_key, const std::string& d_key,
                         int width, int height, const std::string& source);

}  // namespace flexvi
