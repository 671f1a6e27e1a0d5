// Hand-eye refinement on the target's corners when images were given: X and the target's
// fixed pose C are chosen to minimise the pixel reprojection error of every corner,
//   u_ik = project(camera, (G_i X)^-1 C P_k)   (eye-in-hand: X = T_flange_camera,
// C = T_base_target; eye-to-hand: G_i = T_flange_base, X = T_base_camera, C = T_flange_target),
// with the camera's intrinsics held fixed. This weighs each pose by how well its image
// actually fixes it, unlike pose consistency, which trusts every PnP pose alike.
#pragma once

#include <vector>

#include "flexvi/camera/camera.h"
#include "flexvi/geometry/rigid3.h"
#include "flexvi/handeye/pose_consistency_refine.h"

namespace flexvi {

struct CornerObservations {
  std::vector<Eigen::Vector3d> object_points;  // target frame
  std::vector<Eigen::Vector2d> image_points;   // pixels
};

struct ReprojectionRefinement {
  Rigid3 X;
  Rigid3 C;
  double rms_px = 0;
  bool converged = true;     // Ceres met a tolerance within max_iterations
  std::string termination;   // Ceres' message
  int iterations = 0;
};

struct ReprojectionRefineOptions {
  HandEyeSolverOptions solver;  // iterations and tolerances (its rounds are not used)
  double huber_px = 2.0;        // robust loss scale: corners off by more count linearly
  void Check() const;
};

ReprojectionRefinement RefineHandEyeByReprojection(const Camera& camera, const std::vector<Rigid3>& G,
                                                   const std::vector<CornerObservations>& views,
                                                   const Rigid3& X0, const Rigid3& C0,
                                                   const ReprojectionRefineOptions& options = {});

}  // namespace flexvi
