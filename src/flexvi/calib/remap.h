// Pixel maps that remove lens distortion (one camera) or rectify a stereo rig: for every
// pixel of the output image, where to sample the source image (cv::remap's map_x,
// map_y; cv::initUndistortRectifyMap's arithmetic).
#pragma once

#include <string>

#include <Eigen/Core>

#include "flexvi/calib/stereo_geometry.h"
#include "flexvi/camera/camera.h"

namespace flexvi {

// height x width, row-major: map(y, x) is the source coordinate of output pixel (x, y).
using PixelMap = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct UndistortMaps {
  PixelMap map_x, map_y;
  Eigen::Matrix3d new_camera_matrix;  // of the undistorted image
};
// `alpha` in [0, 1]: 0 keeps only valid pixels, 1 every source pixel
// (cv::getOptimalNewCameraMatrix). Throws flexvi::Error for another alpha.
// Throws flexvi::Error unless `camera`'s image (a map, a rendered image) is at most the
// largest image flexvi reads (kMaxImagePixels): a camera file may declare 100000 x 100000.
// `what` names the camera ("the left camera").
void RequireMapSizeWithinLimit(const Camera& camera, const std::string& what);

UndistortMaps MakeUndistortMaps(const Camera& camera, double alpha = 0.0);

struct RectifyMaps {
  PixelMap left_x, left_y, right_x, right_y;
  StereoRectification rectification;
};
// The least angle between the baseline and either camera's optical axis that a rig is
// rectified with, in degrees.
inline constexpr double kMinRectifiedBaselineAxisDeg = 5;

// Maps of both cameras onto the rectified images of Rectify(rig, alpha). Throws
// flexvi::Error for a zero baseline or one within kMinRectifiedBaselineAxisDeg of an
// optical axis (rectification is undefined there).
RectifyMaps MakeRectifyMaps(const StereoRig& rig, double alpha = 0.0);

}  // namespace flexvi
