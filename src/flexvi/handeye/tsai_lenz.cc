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

namespace {

// One pass of Tsai-Lenz's rotation: skew(P_A + P_B) P'_X = P_B - P_A, with B's rotations
// conjugated by q (solving for R_X q^T).
Eigen::Matrix3d TsaiRotation(const std::vector<Movement>& used, const Eigen::Matrix3d& q) {
  Eigen::MatrixXd a(3 * used.size(), 3);
  Eigen::VectorXd b(3 * used.size());
  for (size_t k = 0; k < used.size(); ++k) {
    const Eigen::Vector3d pa = ModifiedRodrigues(used[k].A.RotationMatrix());
    const Eigen::Vector3d pb = ModifiedRodrigues(q * used[k].B.RotationMatrix() * q.transpose());
    a.block<3, 3>(3 * k, 0) = Skew(pa + pb);
    b.segment<3>(3 * k) = pb - pa;
  }
  const Eigen::Vector3d p_prime = a.colPivHouseholderQr().solve(b);
  const Eigen::Vector3d p = 2 * p_prime / std::sqrt(1 + p_prime.squaredNorm());
  const double p2 = p.squaredNorm();
  return NearestRotation((1 - p2 / 2) * Eigen::Matrix3d::Identity() +
                         0.5 * (p * p.transpose() + std::sqrt(std::max(0.0, 4 - p2)) * Skew(p)));
}

}  // namespace

Rigid3 SolveTsaiLenz(const std::vector<Movement>& movements, double max_angle_rad) {
  std::vector<Movement> used;
  for (const auto& mv : movements)
    if (LogSO3(mv.A.RotationMatrix()).norm() <= max_angle_rad) used.push_back(mv);
  Require(used.size() >= 2, "Tsai-Lenz needs at least 2 movements rotating less than 170 degrees");
  // P'_X = tan(theta_X / 2) n grows without bound as X's own rotation nears 180 degrees,
  // which ruins the least squares (OpenCV 4.6 has no guard: on the real eye-in-hand set,
  // whose X turns by about 180 degrees, its Tsai is 35x worse than Park). Solve once, then
  // again for X q^T with q the first estimate, which is near the identity.
  const Eigen::Matrix3d first = TsaiRotation(used, Eigen::Matrix3d::Identity());
  Eigen::Matrix3d r = first;
  if (LogSO3(first).norm() > M_PI / 4) r = TsaiRotation(used, first) * first;
  return Rigid3(r, SolveHandEyeTranslation(used, r));
}

}  // namespace flexvi
