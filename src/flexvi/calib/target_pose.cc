#include "flexvi/calib/target_pose.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "flexvi/core/error.h"

namespace flexvi {

Rigid3 SolveTargetPose(const Camera& camera, const std::vector<Eigen::Vector3d>& object_points,
                       const std::vector<Eigen::Vector2d>& image_points, TargetPoseRefinement refinement) {
  Require(object_points.size() == image_points.size() && object_points.size() >= 4,
          "a target pose needs at least 4 points with a pixel each (" + std::to_string(object_points.size()) +
              " points, " + std::to_string(image_points.size()) + " pixels)");
  std::vector<cv::Point3d> o;
  std::vector<cv::Point2d> u;
  for (size_t i = 0; i < object_points.size(); ++i) {
    o.emplace_back(object_points[i].x(), object_points[i].y(), object_points[i].z());
    u.emplace_back(image_points[i].x(), image_points[i].y());
  }
  cv::Mat k;
  cv::eigen2cv(Eigen::Matrix3d(camera.CameraMatrix()), k);
  cv::Vec3d rvec, tvec;
  try {
    cv::solvePnP(o, u, k, camera.Distortion(), rvec, tvec, false, cv::SOLVEPNP_IPPE);
    if (refinement == TargetPoseRefinement::kIterative)
      cv::solvePnP(o, u, k, camera.Distortion(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
  } catch (const cv::Exception&) {
    throw Error("cannot solve the target's pose from " + std::to_string(o.size()) +
                " points: they are degenerate (collinear, or not a planar target with z = 0)");
  }
  return Rigid3::FromAxisAngle(Eigen::Vector3d(rvec[0], rvec[1], rvec[2]), Eigen::Vector3d(tvec[0], tvec[1], tvec[2]));
}

}  // namespace flexvi
