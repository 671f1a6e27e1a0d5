#include "flexvi/handeye/tsai_lenz.h"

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

Rigid3 SolveTsaiLenz(const std::vector<Movement>& movements, double max_angle_rad) {
  std::vector<Movement> used;
  for (const auto& mv : movements)
    if (LogSO3(mv.A.RotationMatrix()).norm() <= max_angle_rad) used.push_back(mv);
  Require(used.size() >= 2, "Tsai-Lenz needs at least 2 movements rotating less than 170 degrees");
  Eigen::MatrixXd a(3 * used.size(), 3);
  Eigen::VectorXd b(3 * used.size());
  for (size_t k = 0; k < used.size(); ++k) {
    const Eigen::Vector3d pa = ModifiedRodrigues(used[k].A.RotationMatrix());
    const Eigen::Vector3d pb = ModifiedRodrigues(used[k].B.RotationMatrix());
    a.block<3, 3>(3 * k, 0) = Skew(pa + pb);
    b.segment<3>(3 * k) = pb - pa;
  }
  const Eigen::Vector3d p_prime = a.colPivHouseholderQr().solve(b);
  const Eigen::Vector3d p = 2 * p_prime / std::sqrt(1 + p_prime.squaredNorm());
  const double p2 = p.squaredNorm();
  const Eigen::Matrix3d r = NearestRotation((1 - p2 / 2) * Eigen::Matrix3d::Identity() +
                                            0.5 * (p * p.transpose() + std::sqrt(4 - p2) * Skew(p)));
  return Rigid3(r, SolveHandEyeTranslation(used, r));
}

}  // namespace flexvi
