#include "flexvi/camera/camera.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <random>

namespace flexvi {
namespace {

Camera TestCamera(DistortionModel model) {
  std::array<double, kNumIntrinsics> p = {2590.0, 2585.0, 690.0, 512.0, -0.12, 0.35,
                                          0.0011, -0.0007, -0.8, 0, 0, 0};
  if (model == DistortionModel::kRational8) {
    p[9] = 0.05;
    p[10] = 0.2;
    p[11] = -0.3;
  }
  return Camera(1360, 1024, model, p);
}

class CameraModelTest : public ::testing::TestWithParam<DistortionModel> {};

// The projection must be OpenCV's to 1e-9 px over random points and poses.
TEST_P(CameraModelTest, ProjectionEqualsOpenCVProjectPoints) {
  const Camera camera = TestCamera(GetParam());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 20; ++trial) {
    const cv::Vec3d rvec(u(rng) * 0.5, u(rng) * 0.5, u(rng) * 0.5);
    const cv::Vec3d tvec(u(rng) * 50, u(rng) * 50, 600 + 200 * u(rng));
    std::vector<cv::Point3d> points;
    for (int i = 0; i < 50; ++i) points.emplace_back(u(rng) * 120, u(rng) * 90, u(rng) * 5);
    cv::Mat k(3, 3, CV_64F);
    cv::eigen2cv(Eigen::Matrix3d(camera.CameraMatrix()), k);
    std::vector<cv::Point2d> expected;
    cv::projectPoints(points, rvec, tvec, k, camera.Distortion(), expected);
    cv::Matx33d r;
    cv::Rodrigues(rvec, r);
    for (size_t i = 0; i < points.size(); ++i) {
      const cv::Vec3d pc = r * cv::Vec3d(points[i]) + tvec;
      const Eigen::Vector2d got = camera.Project(Eigen::Vector3d(pc[0], pc[1], pc[2]));
      EXPECT_NEAR(got.x(), expected[i].x, 1e-9);
      EXPECT_NEAR(got.y(), expected[i].y, 1e-9);
    }
  }
}

TEST_P(CameraModelTest, UnprojectInvertsProjectAndMatchesOpenCV) {
  const Camera camera = TestCamera(GetParam());
  cv::Mat k(3, 3, CV_64F);
  cv::eigen2cv(Eigen::Matrix3d(camera.CameraMatrix()), k);
  std::vector<cv::Point2d> pixels;
  for (int y = 0; y <= 1024; y += 128)
    for (int x = 0; x <= 1360; x += 170) pixels.emplace_back(x, y);
  std::vector<cv::Point2d> normalised;
  cv::undistortPoints(pixels, normalised, k, camera.Distortion(), cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT, 200, 0));
  for (size_t i = 0; i < pixels.size(); ++i) {
    const Eigen::Vector2d px(pixels[i].x, pixels[i].y);
    const Eigen::Vector2d xy = camera.Unproject(px);
    EXPECT_LT((camera.Project(Eigen::Vector3d(xy.x(), xy.y(), 1)) - px).norm(), 1e-8);
    EXPECT_NEAR(xy.x(), normalised[i].x, 1e-6);
    EXPECT_NEAR(xy.y(), normalised[i].y, 1e-6);
  }
}

INSTANTIATE_TEST_SUITE_P(Models, CameraModelTest,
                         ::testing::Values(DistortionModel::kOpenCV5, DistortionModel::kRational8));

}  // namespace
}  // namespace flexvi
