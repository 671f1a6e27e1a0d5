#include "flexvi/handeye/robot_world.h"

#include <Eigen/QR>
#include <Eigen/SVD>

#include "flexvi/core/error.h"
#include "flexvi/handeye/movements.h"

namespace flexvi {

namespace {

Eigen::Matrix3d Unvec(const Eigen::VectorXd& v, int offset) {
  Eigen::Matrix3d m;
  for (int c = 0; c < 3; ++c) m.col(c) = v.segment<3>(offset + 3 * c);
  return m;
}

// Given both rotations: R_A t_X - t_Z = R_Z t_B - t_A, least squares in (t_X, t_Z).
RobotWorldSolution WithTranslations(const std::vector<Rigid3>& A, const std::vector<Rigid3>& B,
                                    const Eigen::Matrix3d& rx, const Eigen::Matrix3d& rz) {
  Eigen::MatrixXd m(3 * A.size(), 6);
  Eigen::VectorXd b(3 * A.size());
  for (size_t i = 0; i < A.size(); ++i) {
    m.block<3, 3>(3 * i, 0) = A[i].RotationMatrix();
    m.block<3, 3>(3 * i, 3) = -Eigen::Matrix3d::Identity();
    b.segment<3>(3 * i) = rz * B[i].translation() - A[i].translation();
  }
  const Eigen::VectorXd t = m.colPivHouseholderQr().solve(b);
  return {Rigid3(rx, Eigen::Vector3d(t.head<3>())), Rigid3(rz, Eigen::Vector3d(t.tail<3>()))};
}

void CheckInput(const std::vector<Rigid3>& A, const std::vector<Rigid3>& B) {
  Require(A.size() == B.size() && A.size() >= 3, "AX = ZB needs at least 3 matched poses");
}

}  // namespace

RobotWorldSolution SolveShah(const std::vector<Rigid3>& A, const std::vector<Rigid3>& B) {
  CheckInput(A, B);
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  Eigen::MatrixXd k(9 * A.size(), 18);
  for (size_t i = 0; i < A.size(); ++i) {
    k.block<9, 9>(9 * i, 0) = Kron3(I, A[i].RotationMatrix());
    k.block<9, 9>(9 * i, 9) = -Kron3(B[i].RotationMatrix().transpose(), I);
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(k, Eigen::ComputeFullV);
  const Eigen::VectorXd v = svd.matrixV().col(17);
  Eigen::Matrix3d rx = Unvec(v, 0), rz = Unvec(v, 9);
  // The null vector has an arbitrary scale and sign: fix them so that det(R_X) = +1.
  const double scale = std::cbrt(rx.determinant());
  Require(std::abs(scale) > 1e-12, "AX = ZB rotation is undetermined: the poses are degenerate");
  return WithTranslations(A, B, NearestRotation(rx / scale), NearestRotation(rz / scale));
}

RobotWorldSolution SolveLi(const std::vector<Rigid3>& A, const std::vector<Rigid3>& B) {
  CheckInput(A, B);
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  // Unknowns: vec(R_X) 0..8, vec(R_Z) 9..17, t_X 18..20, t_Z 21..23.
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(12 * A.size(), 24);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(12 * A.size());
  for (size_t i = 0; i < A.size(); ++i) {
    const Eigen::Matrix3d ra = A[i].RotationMatrix(), rb = B[i].RotationMatrix();
    const Eigen::Vector3d tb = B[i].translation();
    m.block<9, 9>(12 * i, 0) = Kron3(I, ra);
    m.block<9, 9>(12 * i, 9) = -Kron3(rb.transpose(), I);
    // R_A t_X + t_A = R_Z t_B + t_Z, with R_Z t_B = (t_B^T kron I) vec(R_Z).
    for (int c = 0; c < 3; ++c) m.block<3, 3>(12 * i + 9, 9 + 3 * c) = -tb[c] * I;
    m.block<3, 3>(12 * i + 9, 18) = ra;
    m.block<3, 3>(12 * i + 9, 21) = -I;
    b.segment<3>(12 * i + 9) = -A[i].translation();
  }
  const Eigen::VectorXd x = m.colPivHouseholderQr().solve(b);
  return WithTranslations(A, B, NearestRotation(Unvec(x, 0)), NearestRotation(Unvec(x, 9)));
}

}  // namespace flexvi
