// Rigid3: a rigid transform in 3D (rotation + translation), named T_a_b in code: it
// maps coordinates of a point in frame b to frame a, so T_a_c = T_a_b * T_b_c.
// Quaternions are unit and stored by Eigen; wherever a quaternion is read or written
// as four numbers the order is named in the function (Xyzw / Wxyz).
#pragma once

#include <array>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace flexvi {

using Vector6d = Eigen::Matrix<double, 6, 1>;

// SO(3) exponential: rotation vector (axis * angle, radians) -> rotation matrix.
Eigen::Matrix3d ExpSO3(const Eigen::Vector3d& rotation_vector);
// SO(3) logarithm: rotation matrix -> rotation vector, angle in [0, pi].
Eigen::Vector3d LogSO3(const Eigen::Matrix3d& rotation);
// Skew-symmetric matrix [v]x such that [v]x * w = v x w.
Eigen::Matrix3d Skew(const Eigen::Vector3d& v);

class Rigid3 {
 public:
  Rigid3() : rotation_(Eigen::Quaterniond::Identity()), translation_(Eigen::Vector3d::Zero()) {}
  Rigid3(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& translation)
      : rotation_(rotation.normalized()), translation_(translation) {}
  Rigid3(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation)
      : rotation_(Eigen::Quaterniond(rotation).normalized()), translation_(translation) {}

  // From a 4x4 homogeneous matrix. Throws flexvi::Error when the last row is not
  // 0 0 0 1, a value is not finite, or the rotation is not orthonormal with det +1
  // (within `tolerance` on R^T R - I).
  static Rigid3 FromMatrix(const Eigen::Matrix4d& matrix, double tolerance = 1e-6);
  // Quaternion in x, y, z, w order plus translation.
  static Rigid3 FromQuaternionXyzw(const Eigen::Vector4d& xyzw, const Eigen::Vector3d& t);
  // Quaternion in w, x, y, z order plus translation.
  static Rigid3 FromQuaternionWxyz(const Eigen::Vector4d& wxyz, const Eigen::Vector3d& t);
  // Rotation vector (axis-angle, radians) plus translation.
  static Rigid3 FromAxisAngle(const Eigen::Vector3d& rotation_vector, const Eigen::Vector3d& t);
  // SE(3) exponential of the twist (rho, phi): rho translation part, phi rotation vector.
  static Rigid3 Exp(const Vector6d& twist);

  // SE(3) logarithm, the inverse of Exp: (rho, phi).
  Vector6d Log() const;
  Rigid3 Inverse() const;
  Rigid3 operator*(const Rigid3& other) const;
  Eigen::Vector3d operator*(const Eigen::Vector3d& point) const;

  const Eigen::Quaterniond& rotation() const { return rotation_; }
  const Eigen::Vector3d& translation() const { return translation_; }
  Eigen::Matrix3d RotationMatrix() const { return rotation_.toRotationMatrix(); }
  Eigen::Matrix4d Matrix() const;
  Eigen::Vector3d AxisAngle() const { return LogSO3(RotationMatrix()); }
  Eigen::Vector4d QuaternionXyzw() const;
  Eigen::Vector4d QuaternionWxyz() const;
  // Roll, pitch, yaw in radians, R = Rz(yaw) * Ry(pitch) * Rx(roll) (the ROS/URDF order).
  Eigen::Vector3d RollPitchYaw() const;

 private:
  Eigen::Quaterniond rotation_;
  Eigen::Vector3d translation_;
};

// The 6-vector (rotation vector, translation) in which solvers hold a pose as parameters
// (Ceres' angle-axis convention), and back.
std::array<double, 6> ToRotationVectorTranslation(const Rigid3& t);
Rigid3 FromRotationVectorTranslation(const std::array<double, 6>& p);

// Angle in radians of the rotation that takes a to b.
double RotationAngleBetween(const Rigid3& a, const Rigid3& b);
// Euclidean distance between the translations of a and b.
double TranslationDistance(const Rigid3& a, const Rigid3& b);

}  // namespace flexvi
