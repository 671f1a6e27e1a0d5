#include "flexvi/geometry/rigid3.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "flexvi/core/error.h"

namespace flexvi {
namespace {

Rigid3 RandomRigid(std::mt19937& rng, double max_angle = M_PI) {
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::Vector3d axis(u(rng), u(rng), u(rng));
  axis.normalize();
  const double angle = std::abs(u(rng)) * max_angle;
  return Rigid3::FromAxisAngle(axis * angle, Eigen::Vector3d(u(rng), u(rng), u(rng)) * 500);
}

TEST(Rigid3Test, ExpLogRoundTripOnRandomTransforms) {
  std::mt19937 rng(7);
  for (int i = 0; i < 200; ++i) {
    const Rigid3 t = RandomRigid(rng, 3.1);
    const Rigid3 back = Rigid3::Exp(t.Log());
    EXPECT_LT((back.Matrix() - t.Matrix()).norm(), 1e-9) << i;
  }
}

TEST(Rigid3Test, InverseComposesToIdentity) {
  std::mt19937 rng(8);
  for (int i = 0; i < 200; ++i) {
    const Rigid3 t = RandomRigid(rng);
    EXPECT_LT(((t * t.Inverse()).Matrix() - Eigen::Matrix4d::Identity()).norm(), 1e-9);
    EXPECT_LT(((t.Inverse() * t).Matrix() - Eigen::Matrix4d::Identity()).norm(), 1e-9);
  }
}

TEST(Rigid3Test, CompositionMatchesMatrixProductAndNamingConvention) {
  std::mt19937 rng(9);
  const Rigid3 T_a_b = RandomRigid(rng), T_b_c = RandomRigid(rng);
  const Eigen::Vector3d p_c(1, 2, 3);
  const Rigid3 T_a_c = T_a_b * T_b_c;
  EXPECT_LT((T_a_c.Matrix() - T_a_b.Matrix() * T_b_c.Matrix()).norm(), 1e-9);
  EXPECT_LT((T_a_c * p_c - T_a_b * (T_b_c * p_c)).norm(), 1e-9);
}

TEST(Rigid3Test, SO3ExpLogAndSmallAngles) {
  std::mt19937 rng(10);
  std::uniform_real_distribution<double> u(-1, 1);
  for (double scale : {1e-10, 1e-6, 0.1, 1.0, 3.14}) {
    Eigen::Vector3d w(u(rng), u(rng), u(rng));
    w = w.normalized() * scale;
    EXPECT_LT((LogSO3(ExpSO3(w)) - w).norm(), 1e-9 * std::max(1.0, scale));
    const Eigen::Matrix3d r = ExpSO3(w);
    EXPECT_LT((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  }
  // Angle near pi: the rotation must still round-trip.
  const Eigen::Vector3d w = Eigen::Vector3d(0, 0.6, 0.8) * (M_PI - 1e-7);
  EXPECT_LT((ExpSO3(LogSO3(ExpSO3(w))) - ExpSO3(w)).norm(), 1e-9);
}

TEST(Rigid3Test, QuaternionOrdersAndAngleBetween) {
  const Rigid3 t = Rigid3::FromAxisAngle(Eigen::Vector3d(0, 0, M_PI / 2), Eigen::Vector3d(1, 2, 3));
  const Eigen::Vector4d xyzw = t.QuaternionXyzw();
  EXPECT_NEAR(xyzw[2], std::sin(M_PI / 4), 1e-12);
  EXPECT_NEAR(xyzw[3], std::cos(M_PI / 4), 1e-12);
  const Rigid3 back = Rigid3::FromQuaternionWxyz(t.QuaternionWxyz(), t.translation());
  EXPECT_LT((back.Matrix() - t.Matrix()).norm(), 1e-12);
  EXPECT_NEAR(RotationAngleBetween(Rigid3(), t), M_PI / 2, 1e-12);
  EXPECT_NEAR(TranslationDistance(Rigid3(), t), std::sqrt(14.0), 1e-12);
  EXPECT_NEAR(t.RollPitchYaw()[2], M_PI / 2, 1e-12);
}

TEST(Rigid3Test, FromMatrixRejectsBadInput) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  EXPECT_NO_THROW(Rigid3::FromMatrix(m));
  m(0, 0) = 1.1;
  EXPECT_THROW(Rigid3::FromMatrix(m), Error);
  m = Eigen::Matrix4d::Identity();
  m(3, 0) = 1;
  EXPECT_THROW(Rigid3::FromMatrix(m), Error);
  m = Eigen::Matrix4d::Identity();
  m(1, 3) = std::nan("");
  EXPECT_THROW(Rigid3::FromMatrix(m), Error);
  m = Eigen::Matrix4d::Identity();
  m(2, 2) = -1;  // A reflection.
  EXPECT_THROW(Rigid3::FromMatrix(m), Error);
}

}  // namespace
}  // namespace flexvi
