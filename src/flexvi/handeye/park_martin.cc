#include "flexvi/handeye/park_martin.h"

#include <Eigen/Eigenvalues>

#include "flexvi/core/error.h"

namespace flexvi {

Rigid3 SolveParkMartin(const std::vector<Movement>& movements) {
  Require(movements.size() >= 2, "Park-Martin needs at least 2 movements");
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  for (const auto& mv : movements)
    m += LogSO3(mv.B.RotationMatrix()) * LogSO3(mv.A.RotationMatrix()).transpose();
  // (M^T M)^(-1/2) through its eigen-decomposition (symmetric positive definite when the
  // rotation axes are not all parallel).
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(m.transpose() * m);
  Require(eig.eigenvalues().minCoeff() > 1e-12 * eig.eigenvalues().maxCoeff(),
          "the movements' rotation axes are all parallel: X's rotation is undetermined");
  const Eigen::Matrix3d inv_sqrt =
      eig.eigenvectors() * eig.eigenvalues().cwiseSqrt().cwiseInverse().asDiagonal() *
      eig.eigenvectors().transpose();
  const Eigen::Matrix3d r = NearestRotation(inv_sqrt * m.transpose());
  return Rigid3(r, SolveHandEyeTranslation(movements, r));
}

}  // namespace flexvi
