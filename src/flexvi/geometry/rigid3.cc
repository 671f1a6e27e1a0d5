#include "flexvi/geometry/rigid3.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "flexvi/core/error.h"

namespace flexvi {

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

Eigen::Matrix3d ExpSO3(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-12) return Eigen::Matrix3d::Identity() + Skew(w);
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

Eigen::Vector3d LogSO3(const Eigen::Matrix3d& r) {
  // Through the quaternion: stable near 0 and near pi, unlike acos((tr - 1) / 2).
  Eigen::Quaterniond q(r);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const double sin_half = q.vec().norm();
  if (sin_half < 1e-12) return 2.0 * q.vec();
  const double angle = 2.0 * std::atan2(sin_half, q.w());
  return q.vec() * (angle / sin_half);
}

namespace {

// Left Jacobian V of SO(3): t = V * rho in the SE(3) exponential.
Eigen::Matrix3d LeftJacobianSO3(const Eigen::Vector3d& phi) {
  const double a = phi.norm();
  const Eigen::Matrix3d k = Skew(phi);
  if (a < 1e-8) return Eigen::Matrix3d::Identity() + 0.5 * k + k * k / 6.0;
  return Eigen::Matrix3d::Identity() + (1 - std::cos(a)) / (a * a) * k +
         (a - std::sin(a)) / (a * a * a) * k * k;
}

}  // namespace

Rigid3 Rigid3::FromMatrix(const Eigen::Matrix4d& m, double tolerance) {
  Require(m.allFinite(), "a pose matrix holds NaN or infinity: check the pose file");
  Require(std::abs(m(3, 0)) < 1e-9 && std::abs(m(3, 1)) < 1e-9 && std::abs(m(3, 2)) < 1e-9 &&
              std::abs(m(3, 3) - 1) < 1e-9,
          "a pose matrix's last row is not 0 0 0 1: give 4x4 homogeneous matrices");
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  const double off = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  Require(off < tolerance && r.determinant() > 0,
          "a pose's rotation is not orthonormal (|R^T R - I| = " + std::to_string(off) +
              "): check the pose file's units and layout (row-major 4x4)");
  return Rigid3(r, m.topRightCorner<3, 1>());
}

Rigid3 Rigid3::FromQuaternionXyzw(const Eigen::Vector4d& q, const Eigen::Vector3d& t) {
  Require(q.allFinite() && t.allFinite() && q.norm() > 1e-9,
          "a quaternion or translation is NaN or zero: check the pose file");
  return Rigid3(Eigen::Quaterniond(q[3], q[0], q[1], q[2]), t);
}

Rigid3 Rigid3::FromQuaternionWxyz(const Eigen::Vector4d& q, const Eigen::Vector3d& t) {
  return FromQuaternionXyzw(Eigen::Vector4d(q[1], q[2], q[3], q[0]), t);
}

Rigid3 Rigid3::FromAxisAngle(const Eigen::Vector3d& w, const Eigen::Vector3d& t) {
  return Rigid3(ExpSO3(w), t);
}

Rigid3 Rigid3::Exp(const Vector6d& twist) {
  const Eigen::Vector3d rho = twist.head<3>(), phi = twist.tail<3>();
  return Rigid3(ExpSO3(phi), LeftJacobianSO3(phi) * rho);
}

Vector6d Rigid3::Log() const {
  const Eigen::Vector3d phi = AxisAngle();
  Vector6d out;
  out.head<3>() = LeftJacobianSO3(phi).inverse() * translation_;
  out.tail<3>() = phi;
  return out;
}

Rigid3 Rigid3::Inverse() const {
  const Eigen::Quaterniond inv = rotation_.conjugate();
  return Rigid3(inv, -(inv * translation_));
}

Rigid3 Rigid3::operator*(const Rigid3& o) const {
  return Rigid3(rotation_ * o.rotation_, rotation_ * o.translation_ + translation_);
}

Eigen::Vector3d Rigid3::operator*(const Eigen::Vector3d& p) const {
  return rotation_ * p + translation_;
}

Eigen::Matrix4d Rigid3::Matrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = RotationMatrix();
  m.topRightCorner<3, 1>() = translation_;
  return m;
}

Eigen::Vector4d Rigid3::QuaternionXyzw() const {
  Eigen::Quaterniond q = rotation_;
  if (q.w() < 0) q.coeffs() = -q.coeffs();  // Canonical sign: w >= 0.
  return Eigen::Vector4d(q.x(), q.y(), q.z(), q.w());
}

Eigen::Vector4d Rigid3::QuaternionWxyz() const {
  const Eigen::Vector4d q = QuaternionXyzw();
  return Eigen::Vector4d(q[3], q[0], q[1], q[2]);
}

Eigen::Vector3d Rigid3::RollPitchYaw() const {
  const Eigen::Matrix3d r = RotationMatrix();
  const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  const double roll = std::atan2(r(2, 1), r(2, 2));
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  return Eigen::Vector3d(roll, pitch, yaw);
}

std::array<double, 6> ToRotationVectorTranslation(const Rigid3& t) {
  const Eigen::Vector3d w = t.AxisAngle();
  return {w.x(), w.y(), w.z(), t.translation().x(), t.translation().y(), t.translation().z()};
}

Rigid3 FromRotationVectorTranslation(const std::array<double, 6>& p) {
  return Rigid3::FromAxisAngle(Eigen::Vector3d(p[0], p[1], p[2]), Eigen::Vector3d(p[3], p[4], p[5]));
}

double RotationAngleBetween(const Rigid3& a, const Rigid3& b) {
  return a.rotation().angularDistance(b.rotation());
}

double TranslationDistance(const Rigid3& a, const Rigid3& b) {
  return (a.translation() - b.translation()).norm();
}

}  // namespace flexvi
