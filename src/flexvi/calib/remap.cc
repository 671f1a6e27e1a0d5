#include "flexvi/calib/remap.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "flexvi/core/error.h"
#include "flexvi/image/image_header.h"

namespace flexvi {

// Maps are as large as the camera's image (two floats a pixel, and OpenCV's own two
// while they are built): a camera file may declare any size up to 100000 x 100000, so
// no map is larger than the largest image flexvi decodes.
void RequireMapSizeWithinLimit(const Camera& camera, const std::string& what) {
  Require(camera.width() > 0 && camera.height() > 0, "the camera has no image size");
  const double pixels = static_cast<double>(camera.width()) * camera.height();
  Require(pixels <= static_cast<double>(kMaxImagePixels),
          what + "'s image size " + std::to_string(camera.width()) + "x" + std::to_string(camera.height()) + " (" +
              std::to_string(static_cast<int64_t>(pixels / 1e6)) + " megapixels) is over flexvi's limit of " +
              std::to_string(kMaxImagePixels / 1000000) + " megapixels an image: check its image_width and image_height");
}

namespace {

PixelMap ToMap(const cv::Mat& m) {
  PixelMap out(m.rows, m.cols);
  cv::Mat view(m.rows, m.cols, CV_32F, out.data());
  m.copyTo(view);
  return out;
}

void Maps(const Camera& camera, const Eigen::Matrix3d& R, const Eigen::MatrixXd& P, PixelMap* x, PixelMap* y) {
  cv::Mat k, r, p, mx, my;
  cv::eigen2cv(Eigen::Matrix3d(camera.CameraMatrix()), k);
  cv::eigen2cv(R, r);
  cv::eigen2cv(P, p);
  cv::initUndistortRectifyMap(k, camera.Distortion(), r, p, cv::Size(camera.width(), camera.height()), CV_32FC1, mx,
                              my);
  *x = ToMap(mx);
  *y = ToMap(my);
}

}  // namespace

UndistortMaps MakeUndistortMaps(const Camera& camera, double alpha) {
  Require(alpha >= 0 && alpha <= 1, "alpha must be in [0, 1], not " + std::to_string(alpha));
  RequireMapSizeWithinLimit(camera, "the camera");
  cv::Mat k;
  cv::eigen2cv(Eigen::Matrix3d(camera.CameraMatrix()), k);
  const cv::Size size(camera.width(), camera.height());
  const cv::Mat new_k = cv::getOptimalNewCameraMatrix(k, camera.Distortion(), size, alpha, size);
  UndistortMaps out;
  cv::cv2eigen(new_k, out.new_camera_matrix);
  Maps(camera, Eigen::Matrix3d::Identity(), out.new_camera_matrix, &out.map_x, &out.map_y);
  return out;
}

RectifyMaps MakeRectifyMaps(const StereoRig& rig, double alpha) {
  Require(alpha >= 0 && alpha <= 1, "alpha must be in [0, 1], not " + std::to_string(alpha));
  RequireMapSizeWithinLimit(rig.left, "the left camera");
  RequireMapSizeWithinLimit(rig.right, "the right camera");
  // A baseline along a camera's optical axis (one camera behind the other) puts the
  // epipoles inside the images: no rotation makes the rows epipolar lines, and
  // cv::stereoRectify's maps for it are meaningless (they were written, exit 0).
  const Eigen::Vector3d in_right = rig.T_right_left.translation(),
                        in_left = rig.T_right_left.Inverse().translation();
  Require(in_right.norm() > 0,
          "the rig's baseline T is zero: no stereo rig to rectify; check T in the stereo "
          "file");
  const double deg = 180 / M_PI;
  const double to_axis =
      std::min(std::acos(std::min(1.0, std::abs(in_left.z()) / in_left.norm())),
               std::acos(std::min(1.0, std::abs(in_right.z()) / in_right.norm()))) *
      deg;
  if (to_axis < kMinRectifiedBaselineAxisDeg) {
    char text[300];
    std::snprintf(text, sizeof(text),
                  "the rig's baseline lies %.2f degrees from a camera's optical axis "
                  "(under %g: one camera behind the "
                  "other), where rectification is undefined (the epipoles lie in the "
                  "images); check T in the stereo "
                  "file, or match the images without rectifying them",
                  to_axis, kMinRectifiedBaselineAxisDeg);
    throw Error(text);
  }
  RectifyMaps out;
  out.rectification = Rectify(rig, alpha);
  Maps(rig.left, out.rectification.R1, out.rectification.P1, &out.left_x, &out.left_y);
  Maps(rig.right, out.rectification.R2, out.rectification.P2, &out.right_x, &out.right_y);
  return out;
}

}  // namespace flexvi
