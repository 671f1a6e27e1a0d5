#include "flexvi/handeye/andreff.h"

#include <Eigen/QR>

#include "flexvi/core/error.h"

namespace flexvi {

Rigid3 SolveAndreff(const std::vector<Movement>& movements) {
  Require(movements.size() >= 2, "Andreff needs at least 2 movements");
  // Column-major vec: vec(R_A R_X) = (I kron R_A) vec(R_X), vec(R_X R_B) = (R_B^T kron I) vec(R_X).
  // Rotation: (I kron R_A - R_B^T kron I) vec(R_X) = 0; translation:
  // (R_A - I) t_X - (t_B^T kron I) vec(R_X) = -t_A.
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(12 * movements.size(), 12);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(12 * movements.size());
  for (size_t k = 0; k < movements.size(); ++k) {
    const Eigen::Matrix3d ra = movements[k].A.RotationMatrix(), rb = movements[k].B.RotationMatrix();
    const Eigen::Vector3d ta = movements[k].A.translation(), tb = movements[k].B.translation();
    a.block<9, 9>(12 * k, 0) = Kron3(I, ra) - Kron3(rb.transpose(), I);
    for (int c = 0; c < 3; ++c) a.block<3, 3>(12 * k + 9, 3 * c) = -tb[c] * I;
    a.block<3, 3>(12 * k + 9, 9) = ra - I;
    b.segment<3>(12 * k + 9) = -ta;
  }
  // The homogeneous rotation rows fix vec(R_X) only up to scale; the translation rows fix
  // the scale. Solve jointly, then project.
  const Eigen::VectorXd x = a.colPivHouseholderQr().solve(b);
  Eigen::Matrix3d r;
  for (int c = 0; c < 3; ++c) r.col(c) = x.segment<3>(3 * c);
  r = NearestRotation(r);
  return Rigid3(r, SolveHandEyeTranslation(movements, r));
}

}  // namespace flexvi
