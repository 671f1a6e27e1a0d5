#include "flexvi/handeye/park_martin.h"

#include <Eigen/Eigenvalues>

#include "flexvi/core/error.h"

namespace flexvi {

Rigid3 SolveParkMartin(const std::vector<Movement>& movements) {
  Require(movements.size() >= 2, "Park-Martin needs at least 2 movements");
  // Near 180 degrees the log map's sign is noise: choose beta's representation with the
  // sign-free estimate of R_X (a flipped beta alone costs tens of degrees of error).
  const Eigen::Matrix3d ref = SignFreeRotation(movements);
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  for (const auto& mv : movements) {
    const Eigen::Vector3d alpha = LogSO3(mv.A.RotationMatrix()), beta = LogSO3(mv.B.RotationMatrix());
    m += ConsistentSign(alpha, beta, OtherRotationVector(beta), ref) * alpha.transpose();
  }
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
