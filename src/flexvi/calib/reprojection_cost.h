// Reprojection error of one view of a planar target, with analytic Jacobians.
//
// Parameter blocks: intrinsics[kNumIntrinsics] (see camera.h), pose[6] = T_camera_target
// as (rotation vector, translation), and optionally board_warp[2]: the target's bow
// z = w0 * (1 - xn^2) + w1 * (1 - yn^2) (target unit, z into the board), where xn, yn run
// from -1 to 1 across the extent of the target's points (the model mrcal uses).
//
// One residual block a view (2 residuals a point, predicted minus observed pixel) instead
// of one a point: the analytic Jacobian shares the pose's rotation work over the view, and
// the block count stays small for the Schur solver. PointReprojectionError below is the
// same model as a templated functor, used to check these Jacobians against autodiff.
#pragma once

#include <vector>

#include <ceres/cost_function.h>
#include <Eigen/Core>

#include "flexvi/calib/board_extent.h"
#include "flexvi/camera/camera.h"

namespace flexvi {


class ViewReprojectionCost : public ceres::CostFunction {
 public:
  // `aspect_ratio` > 0 ties fx = aspect_ratio * fy (the fx entry is then ignored).
  ViewReprojectionCost(std::vector<Eigen::Vector3d> object_points,
                       std::vector<Eigen::Vector2d> image_points, bool with_warp,
                       const BoardExtent& extent, double aspect_ratio);
  static ceres::CostFunction* Create(std::vector<Eigen::Vector3d> object_points,
                                     std::vector<Eigen::Vector2d> image_points, bool with_warp,
                                     const BoardExtent& extent, double aspect_ratio) {
    return new ViewReprojectionCost(std::move(object_points), std::move(image_points), with_warp,
                                    extent, aspect_ratio);
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  std::vector<Eigen::Vector3d> object_points_;
  std::vector<Eigen::Vector2d> image_points_;
  std::vector<Eigen::Vector2d> warp_basis_;  // (1 - xn^2, 1 - yn^2) per point
  bool with_warp_;
  double aspect_ratio_;
};

// One point's reprojection error as a templated functor (autodiff reference).
struct PointReprojectionError {
  PointReprojectionError(const Eigen::Vector3d& object_point, const Eigen::Vector2d& observed,
                         const Eigen::Vector2d& warp_basis)
      : object_point_(object_point), observed_(observed), warp_basis_(warp_basis) {}
  template <typename T>
  bool operator()(const T* intrinsics, const T* pose, const T* warp, T* residual) const;
  static ceres::CostFunction* Create(const Eigen::Vector3d& object_point,
                                     const Eigen::Vector2d& observed,
                                     const Eigen::Vector2d& warp_basis);

  Eigen::Vector3d object_point_;
  Eigen::Vector2d observed_;
  Eigen::Vector2d warp_basis_;
};

}  // namespace flexvi
