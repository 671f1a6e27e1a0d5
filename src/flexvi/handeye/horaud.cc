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
  // q_A q_X = q_X q_B holds for one sign of q_B only. The hemisphere w >= 0 picks it for
  // small rotations, not near 180 degrees (w near 0, its sign decided by noise): there the
  // sign-free estimate of R_X picks it, as q_B must be close to q_ref^-1 q_A q_ref.
  const Eigen::Quaterniond q_ref(SignFreeRotation(movements));
  Eigen::Matrix4d s = Eigen::Matrix4d::Zero();
  for (const auto& mv : movements) {
    const Eigen::Quaterniond qa = mv.A.rotation();
    Eigen::Quaterniond qb = mv.B.rotation();
    if (qb.coeffs().dot((q_ref.conjugate() * qa * q_ref).coeffs()) < 0) qb.coeffs() = -qb.coeffs();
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
