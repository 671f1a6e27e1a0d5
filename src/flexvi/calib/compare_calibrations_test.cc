#include "flexvi/calib/compare_calibrations.h"

#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Geometry>

#include "flexvi/core/error.h"

namespace flexvi {
namespace {

Camera Pinhole(double fx, double fy, double cx, double cy, std::array<double, 5> d = {0, 0, 0, 0, 0}) {
  std::array<double, kNumIntrinsics> p{};
  p[0] = fx, p[1] = fy, p[2] = cx, p[3] = cy;
  for (int i = 0; i < 5; ++i) p[4 + i] = d[i];
  return Camera(1280, 960, DistortionModel::kOpenCV5, p);
}

// B's focal lengths 1% longer, principal point at the centre: by symmetry no rotation
// helps, and a pixel q moves to cx + 1.01 (q - c) in B: |difference| = 0.01 |q - c|.
TEST(CompareCameras, ScaledFocalLengthGivesTheKnownDifference) {
  const Camera a = Pinhole(1000, 1000, 640, 480), b = Pinhole(1010, 1010, 640, 480);
  const ProjectionDifference d = CompareCameras(a, b, CameraCompareOptions());
  double mean = 0, max = 0;
  for (const auto& q : d.pixels) {
    const double e = 0.01 * (q - Eigen::Vector2d(640, 480)).norm();
    mean += e / d.pixels.size();
    max = std::max(max, e);
  }
  EXPECT_EQ(d.pixels_compared, static_cast<int>(d.pixels.size()));
  EXPECT_LT(d.rotation_deg, 1e-6);
  EXPECT_NEAR(d.mean_px, mean, 1e-6);
  EXPECT_NEAR(d.max_px, max, 1e-6);
  EXPECT_NEAR(d.mean_px_uncompensated, mean, 1e-6);
  for (size_t i = 0; i < d.pixels.size(); ++i)
    EXPECT_NEAR(d.difference_px[i], 0.01 * (d.pixels[i] - Eigen::Vector2d(640, 480)).norm(), 1e-6);
}

// One lens, its frame rotated by 0.4 degrees in calibration B (the rigs' rotations differ
// by it, the intrinsics are identical): uncompensated, the pixels differ by about
// f tan(0.4 deg) = 7 px; the fitted rotation is the 0.4 degrees and the rest is ~0.
TEST(CompareCameras, RotatedFrameIsCompensated) {
  const Camera cam = Pinhole(1000, 1002, 650, 470, {-0.2, 0.08, 0.001, -0.0005, 0});
  const Eigen::Matrix3d r_true = Eigen::AngleAxisd(0.4 * M_PI / 180, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
  const ProjectionDifference d = CompareCameras(cam, cam, CameraCompareOptions(), r_true.transpose());
  EXPECT_GT(d.mean_px_uncompensated, 5.0);
  EXPECT_NEAR(d.rotation_deg, 0.4, 1e-6);
  EXPECT_LT(d.max_px, 1e-5);
  CameraCompareOptions fixed;
  fixed.fit_rotation = false;
  const ProjectionDifference u = CompareCameras(cam, cam, fixed, r_true.transpose());
  EXPECT_GT(u.mean_px, 5.0);
  EXPECT_NEAR(u.mean_px, d.mean_px_uncompensated, 1e-9);
}

// A principal point 4 px apart is mostly, not wholly, a rotation: compensated, the
// difference is far below the 4 px the parameters suggest, and not zero.
TEST(CompareCameras, PrincipalPointShiftIsMostlyARotation) {
  const ProjectionDifference d =
      CompareCameras(Pinhole(1000, 1000, 640, 480), Pinhole(1000, 1000, 644, 480), CameraCompareOptions());
  EXPECT_NEAR(d.mean_px_uncompensated, 4.0, 1e-6);
  EXPECT_NEAR(d.rotation_deg, std::atan(4.0 / 1000) * 180 / M_PI, 0.05);
  EXPECT_LT(d.mean_px, 1.0);
  EXPECT_GT(d.max_px, 0.1);
}

TEST(CompareCameras, DifferentImageSizesAreRefused) {
  const Camera a = Pinhole(1000, 1000, 640, 480);
  const Camera b(640, 480, DistortionModel::kOpenCV5, a.params());
  EXPECT_THROW(CompareCameras(a, b, CameraCompareOptions()), Error);
}

TEST(CompareStereoRigs, KnownBaselineAndRotationDifference) {
  const Camera cam = Pinhole(1000, 1000, 640, 480);
  const StereoRig a{cam, cam, Rigid3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-100, 0, 0))};
  const Eigen::Matrix3d r = Eigen::AngleAxisd(0.2 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const StereoRig b{cam, cam, Rigid3(r, Eigen::Vector3d(-101, 0, 0))};
  const StereoDifference d = CompareStereoRigs(a, b, CameraCompareOptions());
  EXPECT_NEAR(d.baseline_a, 100, 1e-9);
  EXPECT_NEAR(d.baseline_b, 101, 1e-9);
  EXPECT_NEAR(d.rotation_deg, 0.2, 1e-9);
  EXPECT_NEAR(d.translation_direction_deg, 0, 1e-9);
  EXPECT_LT(d.left.max_px, 1e-6);     // identical left cameras
  // The right cameras, one lens, look 0.2 degrees apart in the left frames: about
  // f tan(0.2 deg) = 3.5 px apart with the rigs' rotations as given, the fitted rotation
  // is the 0.2 degrees, and nothing remains after it.
  double expected = 0;
  for (const auto& q : d.right.pixels) {
    const Eigen::Vector3d v = r * Eigen::Vector3d((q.x() - 640) / 1000, (q.y() - 480) / 1000, 1);
    expected += (Eigen::Vector2d(1000 * v.x() / v.z() + 640, 1000 * v.y() / v.z() + 480) - q).norm();
  }
  expected /= d.right.pixels.size();
  EXPECT_NEAR(d.right.mean_px_uncompensated, expected, 1e-6);
  EXPECT_NEAR(expected, 1000 * std::tan(0.2 * M_PI / 180), 0.6);
  EXPECT_NEAR(d.right.rotation_deg, 0.2, 1e-6);
  EXPECT_LT(d.right.max_px, 1e-5);
  EXPECT_GT(d.rectified_mean_px, 0.5);
  // A rig compared with itself: nothing differs, the rectification included.
  const StereoDifference same = CompareStereoRigs(b, b, CameraCompareOptions());
  EXPECT_LT(same.rotation_deg, 1e-9);
  EXPECT_LT(same.left.max_px + same.right.max_px + same.right.mean_px_uncompensated, 1e-6);
  EXPECT_LT(same.rectified_max_px, 1e-9);
}

}  // namespace
}  // namespace flexvi
