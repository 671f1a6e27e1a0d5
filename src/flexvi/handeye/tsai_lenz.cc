#include "flexvi/handeye/tsai_lenz.h"

#include <algorithm>
#include <cmath>

#include "flexvi/core/error.h"

namespace flexvi {

namespace {

Eigen::Vector3d ModifiedRodrigues(const Eigen::Matrix3d& r) {
  const Eigen::Vector3d w = LogSO3(r);
  const double angle = w.norm();
  if (angle < 1e-15) return Eigen::Vector3d::Zero();
  return 2 * std::sin(angle / 2) * w / angle;
}

}  // namespace

Rigid3 SolveTsaiLenz(const std::vector<Movement>& movements) {
  Require(movements.size() >= 2, "Tsai-Lenz needs at least 2 movements");
  // Solve for R' = R_X q^T with B' = q R_B q^T (A R' = R' B'), q the sign-free estimate:
  // R' is near the identity, where P'_X = tan(theta / 2) n is well conditioned.
  const Eigen::Matrix3d q = SignFreeRotation(movements);
  Eigen::MatrixXd a(3 * movements.size(), 3);
  Eigen::VectorXd b(3 * movements.size());
  for (size_t k = 0; k < movements.size(); ++k) {
    const Eigen::Vector3d pa = ModifiedRodrigues(movements[k].A.RotationMatrix());
    const Eigen::Vector3d pb0 = ModifiedRodrigues(q * movements[k].B.RotationMatrix() * q.transpose());
    // The other representation of a rotation flips P; R' is about the identity.
    const Eigen::Vector3d pb = ConsistentSign(pa, pb0, -pb0, Eigen::Matrix3d::Identity());
    a.block<3, 3>(3 * k, 0) = Skew(pa + pb);
    b.segment<3>(3 * k) = pb - pa;
  }
  const Eigen::Vector3d p_prime = a.colPivHouseholderQr().solve(b);
  const Eigen::Vector3d p = 2 * p_prime / std::sqrt(1 + p_prime.squaredNorm());
  const double p2 = p.squaredNorm();
  const Eigen::Matrix3d r_prime =
      NearestRotation((1 - p2 / 2) * Eigen::Matrix3d::Identity() +
                      0.5 * (p * p.transpose() + std::sqrt(std::max(0.0, 4 - p2)) * Skew(p)));
  const Eigen::Matrix3d r = r_prime * q;
  return Rigid3(r, SolveHandEyeTranslation(movements, r));
}

}  // namespace flexvi
