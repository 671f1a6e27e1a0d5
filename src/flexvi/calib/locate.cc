#include "flexvi/calib/locate.h"

#include <cmath>
#include <cstdio>
#include <string>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "flexvi/calib/stereo_calibration.h"
#include "flexvi/calib/target_pose.h"
#include "flexvi/core/error.h"

namespace flexvi {

namespace {
std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.4g", v);
  return buf;
}
}  // namespace

TargetLocation LocateTarget(const Camera& camera, const Pattern& pattern, const Detection& d) {
  Require(d.found, d.file + ": " + (d.reason.empty() ? "target not found" : d.reason));
  Require(d.width == camera.width() && d.height == camera.height(),
          "the image is " + std::to_string(d.width) + "x" + std::to_string(d.height) + " but the camera's images are " +
              std::to_string(camera.width()) + "x" + std::to_string(camera.height()));
  // A principal point far outside the image is no lens's (cx = -1e6 gave an RMS of 2e13
  // px and a pose facing away); the camera reader allows any entry up to 1e7.
  Require(std::abs(camera.cx() - 0.5 * camera.width()) <= camera.width() &&
              std::abs(camera.cy() - 0.5 * camera.height()) <= camera.height(),
          "the camera's principal point (" + Num(camera.cx()) + ", " + Num(camera.cy()) +
              ") is far outside its " + std::to_string(camera.width()) + "x" + std::to_string(camera.height()) +
              " image: check its camera_matrix");
  TargetLocation out;
  out.image = d.file;
  const std::vector<Eigen::Vector3d> object = DetectedObjectPoints(pattern, d);  // by id: a view may be partial
  Require(object.size() == d.points.size() && object.size() >= 4, "the detection does not hold the pattern's points");
  const int n = static_cast<int>(object.size());
  out.T_camera_target = SolveTargetPose(camera, object, d.points);
  double sq = 0;
  for (int i = 0; i < n; ++i)
    sq += (camera.Project(out.T_camera_target * object[i]) - d.points[i]).squaredNorm();
  out.rms_px = std::sqrt(sq / n);
  Require(std::isfinite(out.rms_px), "the camera does not project the target's points to finite pixels: check that "
                                     "the camera file is this camera's");
  Require(out.rms_px <= kMaxLocateRmsPx, "the target's points do not fit the camera: reprojection RMS " +
                                             Num(out.rms_px) + " px (at most " + Num(kMaxLocateRmsPx) +
                                             "); check that the camera file is this camera's");
  std::vector<cv::Point2d> plane, ideal;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d xy = camera.Unproject(d.points[i]);
    plane.emplace_back(object[i].x(), object[i].y());
    ideal.emplace_back(camera.fx() * xy.x() + camera.cx(), camera.fy() * xy.y() + camera.cy());
  }
  const cv::Mat h = cv::findHomography(plane, ideal);
  Require(!h.empty(), "no homography of the target plane could be fitted");
  cv::cv2eigen(h, out.homography_target_to_undistorted_px);
  return out;
}

}  // namespace flexvi
