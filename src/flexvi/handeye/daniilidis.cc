#include "flexvi/handeye/daniilidis.h"

#include <cmath>

#include <Eigen/SVD>

#include "flexvi/core/error.h"

namespace flexvi {

namespace {

// Real and dual part of the unit dual quaternion of a rigid transform: q and q' = t q / 2,
// t the pure quaternion of the translation.
struct DualQuaternion {
  Eigen::Quaterniond real, dual;
};

DualQuaternion ToDual(const Rigid3& t) {
  const Eigen::Quaterniond q = t.rotation();
  const Eigen::Quaterniond tq(0, t.translation().x(), t.translation().y(), t.translation().z());
  Eigen::Quaterniond d = tq * q;
  d.coeffs() *= 0.5;
  return {q, d};
}

}  // namespace

Rigid3 SolveDaniilidis(const std::vector<Movement>& movements) {
  Require(movements.size() >= 2, "Daniilidis needs at least 2 movements");
  const Eigen::Quaterniond q_ref(SignFreeRotation(movements));
  // Unknown (q_X, q'_X) in (w, x, y, z, w', x', y', z') order. Per movement, with a, b the
  // vector parts of q_A, q_B and a', b' of the dual parts (Daniilidis eq. 31):
  //   (a - b) w + [a + b]x v = 0,
  //   (a' - b') w + [a' + b']x v + (a - b) w' + [a + b]x v' = 0.
  Eigen::MatrixXd t = Eigen::MatrixXd::Zero(6 * movements.size(), 8);
  for (size_t k = 0; k < movements.size(); ++k) {
    const DualQuaternion da = ToDual(movements[k].A);
    DualQuaternion db = ToDual(movements[k].B);
    if (db.real.coeffs().dot((q_ref.conjugate() * da.real * q_ref).coeffs()) < 0) {
      db.real.coeffs() = -db.real.coeffs();
      db.dual.coeffs() = -db.dual.coeffs();
    }
    const Eigen::Vector3d a = da.real.vec(), b = db.real.vec(), a1 = da.dual.vec(), b1 = db.dual.vec();
    t.block<3, 1>(6 * k, 0) = a - b;
    t.block<3, 3>(6 * k, 1) = Skew(a + b);
    t.block<3, 1>(6 * k + 3, 0) = a1 - b1;
    t.block<3, 3>(6 * k + 3, 1) = Skew(a1 + b1);
    t.block<3, 1>(6 * k + 3, 4) = a - b;
    t.block<3, 3>(6 * k + 3, 5) = Skew(a + b);
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(t, Eigen::ComputeFullV);
  Require(svd.singularValues().size() == 8 && svd.singularValues()(5) > 1e-12 * svd.singularValues()(0),
          "the movements' rotation axes are all parallel: X is undetermined");
  const Eigen::Matrix<double, 8, 1> v1 = svd.matrixV().col(6), v2 = svd.matrixV().col(7);
  const Eigen::Vector4d u1 = v1.head<4>(), w1 = v1.tail<4>(), u2 = v2.head<4>(), w2 = v2.tail<4>();
  // x = l1 v1 + l2 v2 with |q| = 1 and q . q' = 0 (eqs. 34-35): with s = l1 / l2,
  // s^2 u1.w1 + s (u1.w2 + u2.w1) + u2.w2 = 0; of its two roots take the one that gives
  // the larger s^2 u1.u1 + 2 s u1.u2 + u2.u2, then l2 from |q| = 1.
  const double qa = u1.dot(w1), qb = u1.dot(w2) + u2.dot(w1), qc = u2.dot(w2);
  double best_s = 0, best_val = -1;
  auto consider = [&](double s) {
    const double val = s * s * u1.dot(u1) + 2 * s * u1.dot(u2) + u2.dot(u2);
    if (val > best_val) best_val = val, best_s = s;
  };
  if (std::abs(qa) < 1e-14 * (std::abs(qb) + std::abs(qc) + 1e-300)) {
    Require(std::abs(qb) > 0, "Daniilidis: the null space does not fix X (degenerate movements)");
    consider(-qc / qb);
  } else {
    const double disc = std::max(0.0, qb * qb - 4 * qa * qc);
    consider((-qb + std::sqrt(disc)) / (2 * qa));
    consider((-qb - std::sqrt(disc)) / (2 * qa));
  }
  Require(best_val > 0, "Daniilidis: no unit solution in the null space (degenerate movements)");
  const double l2 = 1 / std::sqrt(best_val), l1 = best_s * l2;
  const Eigen::Matrix<double, 8, 1> x = l1 * v1 + l2 * v2;
  const Eigen::Quaterniond q(x[0], x[1], x[2], x[3]), qd(x[4], x[5], x[6], x[7]);
  Eigen::Quaterniond tq = qd * q.conjugate();  // t = 2 q' q*
  const Eigen::Vector3d trans = 2 * tq.vec();
  return Rigid3(q.normalized(), trans);
}

}  // namespace flexvi
