#include "flexvi/handeye/horaud.h"

#include <Eigen/Eigenvalues>

#include "flexvi/core/error.h"

namespace flexvi {

namespace {

// Matrices of left and right quaternion multiplication, (w, x, y, z) order:
// q * p = Left(q) p, p * q = Right(q) p.
Eigen::Matrix4d Left(const Eigen::Quaterniond& q) {
  Eigen::Matrix4d m;
  m << q.w(), -q.x(), -q.y(), -q.z(), q.x(), q.w(), -q.z(), q.y(), q.y(), q.z(), q.w(), -q.x(),
      q.z(), -q.y(), q.x(), q.w();
  return m;
}

Eigen::Matrix4d Right(const Eigen::Quaterniond& q) {
  Eigen::Matrix4d m;
  m << q.w(), -q.x(), -q.y(), -q.z(), q.x(), q.w(), q.z(), -q.y(), q.y(), -q.z(), q.w(), q.x(),
      q.z(), q.y(), -q.x(), q.w();
  return m;
}

}  // namespace

Rigid3 SolveHoraud(const std::vector<Movement>& movements) {
  Require(movements.size() >= 2, "Horaud-Dornaika needs at least 2 movements");
  Eigen::Matrix4d s = Eigen::Matrix4d::Zero();
  for (const auto& mv : movements) {
    Eigen::Quaterniond qa = mv.A.rotation(), qb = mv.B.rotation();
    if (qa.w() < 0) qa.coeffs() = -qa.coeffs();  // same hemisphere for A and B
    if (qb.w() < 0) qb.coeffs() = -qb.coeffs();
    const Eigen::Matrix4d d = Left(qa) - Right(qb);
    s += d.transpose() * d;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(s);
  const Eigen::Vector4d v = eig.eigenvectors().col(0);  // smallest eigenvalue first
  const Eigen::Quaterniond qx(v[0], v[1], v[2], v[3]);
  const Eigen::Matrix3d r = qx.normalized().toRotationMatrix();
  return Rigid3(r, SolveHandEyeTranslation(movements, r));
}

}  // namespace flexvi
