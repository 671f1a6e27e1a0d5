#pragma once
// The pose of a planar target in one camera from its points: the one PnP of flexvi.
#include <vector>

#include <Eigen/Core>

#include "flexvi/camera/camera.h"
#include "flexvi/geometry/rigid3.h"

namespace flexvi {

enum class TargetPoseRefinement {
  kNone,       // IPPE's closed form alone: a start for a solver that refines the pose anyway
  kIterative,  // IPPE, then OpenCV's iterative PnP (Levenberg-Marquardt on the reprojection)
};

// T_camera_target of a planar target (z = 0) from at least 4 of its points and their pixels,
// through the camera's distortion. IPPE: T. Collins and A. Bartoli, "Infinitesimal
// Plane-Based Pose Estimation", IJCV 109(3), 2014.
Rigid3 SolveTargetPose(const Camera& camera, const std::vector<Eigen::Vector3d>& object_points,
                       const std::vector<Eigen::Vector2d>& image_points,
                       TargetPoseRefinement refinement = TargetPoseRefinement::kIterative);

}  // namespace flexvi
