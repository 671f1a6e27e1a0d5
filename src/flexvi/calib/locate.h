// The pose of a target fixed in the cell (a feeder, a fixture) from one image and the
// camera's intrinsics: T_camera_target, its reprojection error, and the homography of the
// target plane to undistorted pixels.
#pragma once

#include <string>

#include <Eigen/Core>

#include "flexvi/camera/camera.h"
#include "flexvi/geometry/rigid3.h"
#include "flexvi/target/detect.h"

namespace flexvi {

struct TargetLocation {
  Rigid3 T_camera_target;  // target unit
  double rms_px = 0;       // reprojection RMS of the pattern's points
  // Target plane (x, y in the target unit) to undistorted pixels (fx x' + cx, fy y' + cy).
  Eigen::Matrix3d homography_target_to_undistorted_px = Eigen::Matrix3d::Identity();
  std::string image;
};

// A located target's reprojection RMS is at most this: real images with their camera's
// calibration give 0.2-0.4 px, another camera's intrinsics tens to 1e13.
constexpr double kMaxLocateRmsPx = 10.0;

// Throws flexvi::Error when the target was not found, the image is not the camera's size,
// the camera's principal point is far outside its image, or the points do not fit the
// camera (RMS over kMaxLocateRmsPx).
TargetLocation LocateTarget(const Camera& camera, const Pattern& pattern, const Detection& detection);

}  // namespace flexvi
