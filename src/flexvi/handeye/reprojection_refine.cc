#include "flexvi/handeye/reprojection_refine.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "flexvi/core/error.h"

namespace flexvi {

namespace {

struct HandEyeCornerError {
  HandEyeCornerError(const Camera& camera, const Rigid3& g, const Eigen::Vector3d& p, const Eigen::Vector2d& u)
      : intrinsics_(camera.params()), g_inv_(g.Inverse()), point_(p), observed_(u) {}

  template <typename T>
  bool operator()(const T* x, const T* c, T* residual) const {
    // p_camera = X^-1 G^-1 C p.
    const T p[3] = {T(point_.x()), T(point_.y()), T(point_.z())};
    T pb[3];
    ceres::AngleAxisRotatePoint(c, p, pb);
    for (int k = 0; k < 3; ++k) pb[k] += c[3 + k];
    const Eigen::Matrix<T, 3, 1> pf =
        g_inv_.RotationMatrix().cast<T>() * Eigen::Matrix<T, 3, 1>(pb[0], pb[1], pb[2]) +
        g_inv_.translation().cast<T>();
    const T shifted[3] = {pf[0] - x[3], pf[1] - x[4], pf[2] - x[5]};
    const T minus_w[3] = {-x[0], -x[1], -x[2]};
    T pc[3];
    ceres::AngleAxisRotatePoint(minus_w, shifted, pc);
    T in[kNumIntrinsics];
    for (int k = 0; k < kNumIntrinsics; ++k) in[k] = T(intrinsics_[k]);
    T pixel[2];
    ProjectToPixel(in, pc, pixel);
    residual[0] = pixel[0] - observed_.x();
    residual[1] = pixel[1] - observed_.y();
    return true;
  }

  static ceres::CostFunction* Create(const Camera& camera, const Rigid3& g, const Eigen::Vector3d& p,
                                     const Eigen::Vector2d& u) {
    return new ceres::AutoDiffCostFunction<HandEyeCornerError, 2, 6, 6>(new HandEyeCornerError(camera, g, p, u));
  }

  std::array<double, kNumIntrinsics> intrinsics_;
  Rigid3 g_inv_;
  Eigen::Vector3d point_;
  Eigen::Vector2d observed_;
};

}  // namespace

void ReprojectionRefineOptions::Check() const {
  solver.Check();
  Require(huber_px > 0, "the Huber loss scale must be positive (pixels)");
}

ReprojectionRefinement RefineHandEyeByReprojection(const Camera& camera, const std::vector<Rigid3>& G,
                                                   const std::vector<CornerObservations>& views,
                                                   const Rigid3& X0, const Rigid3& C0,
                                                   const ReprojectionRefineOptions& o) {
  o.Check();
  Require(G.size() == views.size() && G.size() >= 3, "reprojection refinement needs 3 or more views");
  std::array<double, 6> x = ToRotationVectorTranslation(X0), c = ToRotationVectorTranslation(C0);
  ceres::Problem problem;
  int count = 0;
  for (size_t i = 0; i < G.size(); ++i)
    for (size_t k = 0; k < views[i].object_points.size(); ++k, ++count)
      problem.AddResidualBlock(
          HandEyeCornerError::Create(camera, G[i], views[i].object_points[k], views[i].image_points[k]),
          new ceres::HuberLoss(o.huber_px), x.data(), c.data());
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.logging_type = ceres::SILENT;
  so.max_num_iterations = o.solver.max_iterations;
  so.function_tolerance = o.solver.function_tolerance;
  so.parameter_tolerance = o.solver.parameter_tolerance;
  so.gradient_tolerance = o.solver.gradient_tolerance;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  Require(summary.IsSolutionUsable(), "hand-eye reprojection refinement failed: " + summary.message);
  ReprojectionRefinement out;
  out.converged = summary.termination_type != ceres::NO_CONVERGENCE;
  out.termination = summary.message;
  out.iterations = static_cast<int>(summary.iterations.size());
  out.X = FromRotationVectorTranslation(x);
  out.C = FromRotationVectorTranslation(c);
  double sq = 0;
  for (size_t i = 0; i < G.size(); ++i) {
    const Rigid3 T_camera_target = (G[i] * out.X).Inverse() * out.C;
    for (size_t k = 0; k < views[i].object_points.size(); ++k)
      sq += (camera.Project(T_camera_target * views[i].object_points[k]) - views[i].image_points[k]).squaredNorm();
  }
  out.rms_px = std::sqrt(sq / std::max(1, count));
  return out;
}

}  // namespace flexvi
