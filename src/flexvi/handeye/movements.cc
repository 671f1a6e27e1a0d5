#include "flexvi/handeye/movements.h"

#include <Eigen/SVD>

namespace flexvi {

std::vector<Movement> BuildMovements(const std::vector<Rigid3>& G, const std::vector<Rigid3>& V,
                                     PairMode mode) {
  std::vector<Movement> out;
  const int n = static_cast<int>(G.size());
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      if (mode == PairMode::kConsecutive && j != i + 1) break;
      out.push_back({i, j, G[j].Inverse() * G[i], V[j] * V[i].Inverse()});
    }
  return out;
}

Eigen::Vector3d SolveHandEyeTranslation(const std::vector<Movement>& movements,
                                        const Eigen::Matrix3d& R_X) {
  Eigen::MatrixXd a(3 * movements.size(), 3);
  Eigen::VectorXd b(3 * movements.size());
  for (size_t k = 0; k < movements.size(); ++k) {
    a.block<3, 3>(3 * k, 0) = movements[k].A.RotationMatrix() - Eigen::Matrix3d::Identity();
    b.segment<3>(3 * k) = R_X * movements[k].B.translation() - movements[k].A.translation();
  }
  return a.colPivHouseholderQr().solve(b);
}

Eigen::Matrix<double, 9, 9> Kron3(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  Eigen::Matrix<double, 9, 9> k;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) k.block<3, 3>(3 * i, 3 * j) = a(i, j) * b;
  return k;
}

Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

}  // namespace flexvi
