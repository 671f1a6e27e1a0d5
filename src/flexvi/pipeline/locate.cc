#include "flexvi/pipeline/locate.h"

#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "flexvi/calib/stereo_calibration.h"
#include "flexvi/core/error.h"
#include "flexvi/calib/target_pose.h"

namespace flexvi {

TargetLocation LocateTarget(const Camera& camera, const Pattern& pattern, const Detection& d) {
  Require(d.found, d.file + ": " + (d.reason.empty() ? "target not found" : d.reason));
  Require(d.width == camera.width() && d.height == camera.height(), "the image is not the camera file's size");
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
