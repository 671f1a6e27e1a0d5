#include "flexvi/handeye/movements.h"

#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "flexvi/core/error.h"

namespace flexvi {

std::vector<Movement> BuildMovements(const std::vector<Rigid3>& G, const std::vector<Rigid3>& V,
                                     PairMode mode) {
  Require(mode != PairMode::kAll || G.size() <= kMaxAllPairsPoses,
          std::to_string(G.size()) + " poses make " + std::to_string(G.size() * (G.size() - 1) / 2) +
              " movement pairs; all pairs are limited to " + std::to_string(kMaxAllPairsPoses) +
              " poses (time and memory grow as the square): use consecutive pairs or fewer poses");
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

Eigen::Matrix3d SignFreeRotation(const std::vector<Movement>& movements) {
  Require(movements.size() >= 2, "hand-eye needs at least 2 movements");
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 9, 9> normal = Eigen::Matrix<double, 9, 9>::Zero();
  for (const auto& mv : movements) {
    const Eigen::Matrix<double, 9, 9> k =
        Kron3(I, mv.A.RotationMatrix()) - Kron3(mv.B.RotationMatrix().transpose(), I);
    normal += k.transpose() * k;
  }
  // Null vector of the stacked system = eigenvector of the normal matrix's smallest
  // eigenvalue; the second smallest must stand clear of it, or R_X is undetermined.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> eig(normal);
  Require(eig.eigenvalues()(1) > 1e-12 * std::max(1e-300, eig.eigenvalues()(8)),
          "the movements' rotation axes are all parallel: X's rotation is undetermined");
  Eigen::Matrix3d r;
  const Eigen::Matrix<double, 9, 1> v = eig.eigenvectors().col(0);
  for (int c = 0; c < 3; ++c) r.col(c) = v.segment<3>(3 * c);
  const double det = r.determinant();
  Require(std::abs(det) > 1e-12, "the movements do not determine X's rotation");
  return NearestRotation(r / std::cbrt(det));
}

Eigen::Vector3d OtherRotationVector(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-12) return w;
  return w * ((angle - 2 * M_PI) / angle);
}

Eigen::Vector3d ConsistentSign(const Eigen::Vector3d& alpha, const Eigen::Vector3d& beta,
                               const Eigen::Vector3d& other, const Eigen::Matrix3d& R_ref, bool* flipped) {
  const Eigen::Vector3d expected = R_ref.transpose() * alpha;
  const bool flip = (other - expected).squaredNorm() < (beta - expected).squaredNorm();
  if (flipped) *flipped = flip;
  return flip ? other : beta;
}

int CountNearHalfTurns(const std::vector<Movement>& movements) {
  int n = 0;
  for (const auto& mv : movements)
    n += LogSO3(mv.A.RotationMatrix()).norm() > (180.0 - kHalfTurnMarginDeg) * M_PI / 180.0;
  return n;
}

double CharacteristicLength(const std::vector<Rigid3>& G, const std::vector<Rigid3>& V) {
  for (const auto* set : {&V, &G}) {
    double sq = 0;
    for (const auto& p : *set) sq += p.translation().squaredNorm();
    if (!set->empty() && sq > 0 && std::isfinite(sq)) return std::sqrt(sq / set->size());
  }
  return 1.0;
}

Rigid3 ScaledTranslation(const Rigid3& t, double factor) { return Rigid3(t.rotation(), t.translation() * factor); }

}  // namespace flexvi
