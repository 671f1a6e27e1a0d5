#include "flexvi/io/stereo_yaml.h"

#include <gtest/gtest.h>

#include <regex>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "flexvi/core/error.h"
#include "flexvi/synth/render.h"

namespace flexvi {
namespace {

// A matrix of a camera_info YAML ("key:\n  rows: R\n  cols: C\n  data: [...]").
cv::Mat RosMatrix(const std::string& text, const std::string& key) {
  const std::regex re(key + R"(:\s*\n\s*rows: (\d+)\s*\n\s*cols: (\d+)\s*\n\s*data: \[([^\]]*)\])");
  std::smatch m;
  if (!std::regex_search(text, m, re)) {
    ADD_FAILURE() << "no " << key;
    return cv::Mat();
  }
  cv::Mat out(std::stoi(m[1]), std::stoi(m[2]), CV_64F);
  std::stringstream data(m[3].str());
  std::string value;
  for (int i = 0; std::getline(data, value, ','); ++i) out.at<double>(i / out.cols, i % out.cols) = std::stod(value);
  return out;
}

StereoRig ExampleRig(double unit_scale) {
  StereoRig rig{ExampleCamera(), ExampleCamera(), Rigid3()};
  rig.right.mutable_params()[0] = 2611;  // fx
  rig.right.mutable_params()[2] = 702;   // cx
  rig.right.mutable_params()[4] = -0.08;  // k1
  rig.T_right_left = Rigid3::FromAxisAngle(Eigen::Vector3d(0.004, -0.03, 0.002),
                                           Eigen::Vector3d(-60, 0.8, 1.5) * unit_scale);
  return rig;
}

// ROS's stereo pipeline on our files: rectify each camera's pixel with its K, D, R, P
// (image_geometry's rectifyPoint is cv::undistortPoints with R and P), then depth from
// disparity as StereoCameraModel does it (baseline = -Tx / fx', Z = fx' baseline / d).
// A point 0.8 m in front of the rig must come out at 0.8 m, on one row in both images, and
// the matrices must be cv::stereoRectify's on the same rig (P's last column in metres),
// whatever the pattern's unit.
TEST(StereoYamlTest, RosFilesAreWhatTheStereoPipelineExpects) {
  const Eigen::Vector3d point_mm(35, -22, 800);  // left camera frame
  for (const auto& [unit, scale] : {std::pair<std::string, double>{"mm", 1.0}, {"m", 1e-3}, {"cm", 0.1}}) {
    const StereoRig rig = ExampleRig(scale);
    const StereoRectification rect = Rectify(rig);
    const std::string left = StereoToRosCameraInfoYaml(rig, rect, unit, true, "left");
    const std::string right = StereoToRosCameraInfoYaml(rig, rect, unit, false, "right");
    // cv::stereoRectify on the same rig, called here.
    cv::Mat k1, k2, r, t, r1, r2, p1, p2, q;
    cv::eigen2cv(Eigen::Matrix3d(rig.left.CameraMatrix()), k1);
    cv::eigen2cv(Eigen::Matrix3d(rig.right.CameraMatrix()), k2);
    cv::eigen2cv(Eigen::Matrix3d(rig.T_right_left.RotationMatrix()), r);
    cv::eigen2cv(Eigen::Vector3d(rig.T_right_left.translation()), t);
    const cv::Size size(rig.left.width(), rig.left.height());
    cv::stereoRectify(k1, rig.left.Distortion(), k2, rig.right.Distortion(), size, r, t, r1, r2, p1, p2, q,
                      cv::CALIB_ZERO_DISPARITY, 0.0, size);
    const double to_m = unit == "mm" ? 1e-3 : unit == "cm" ? 1e-2 : 1.0;
    p1.col(3) *= to_m;
    p2.col(3) *= to_m;
    EXPECT_LT(cv::norm(RosMatrix(left, "rectification_matrix"), r1, cv::NORM_INF), 1e-12) << unit;
    EXPECT_LT(cv::norm(RosMatrix(right, "rectification_matrix"), r2, cv::NORM_INF), 1e-12) << unit;
    EXPECT_LT(cv::norm(RosMatrix(left, "projection_matrix"), p1, cv::NORM_INF), 1e-9) << unit;
    EXPECT_LT(cv::norm(RosMatrix(right, "projection_matrix"), p2, cv::NORM_INF), 1e-9) << unit;
    EXPECT_LT(cv::norm(RosMatrix(right, "camera_matrix"), k2, cv::NORM_INF), 1e-9) << unit;

    const Eigen::Vector3d point = point_mm * scale;
    auto rectified = [&](const std::string& text, const Eigen::Vector2d& px) {
      std::vector<cv::Point2d> in{{px.x(), px.y()}}, out;
      cv::undistortPoints(in, out, RosMatrix(text, "camera_matrix"), RosMatrix(text, "distortion_coefficients"),
                          RosMatrix(text, "rectification_matrix"), RosMatrix(text, "projection_matrix"));
      return out[0];
    };
    const cv::Point2d l = rectified(left, rig.left.Project(point));
    const cv::Point2d rr = rectified(right, rig.right.Project(rig.T_right_left * point));
    const cv::Mat pr = RosMatrix(right, "projection_matrix"), pl = RosMatrix(left, "projection_matrix");
    EXPECT_EQ(pl.at<double>(0, 3), 0.0);
    EXPECT_NEAR(l.y, rr.y, 1e-6) << unit;  // rows aligned
    const double fx = pr.at<double>(0, 0), baseline_m = -pr.at<double>(0, 3) / fx;
    EXPECT_NEAR(baseline_m, rig.T_right_left.translation().norm() * to_m, 1e-12) << unit;
    const double z_m = fx * baseline_m / (l.x - rr.x);
    // Depth along the rectified left camera's axis (R1 rotates the left frame).
    cv::Mat x_rect = r1 * (cv::Mat_<double>(3, 1) << point_mm.x(), point_mm.y(), point_mm.z());
    EXPECT_NEAR(z_m, x_rect.at<double>(2) * 1e-3, 1e-6) << unit;
  }
}

TEST(StereoYamlTest, UnknownUnitIsAnError) {
  const StereoRig rig = ExampleRig(1.0);
  EXPECT_THROW(StereoToRosCameraInfoYaml(rig, Rectify(rig), "furlong", true, "left"), Error);
  EXPECT_DOUBLE_EQ(MetresPerUnit("in"), 0.0254);
}

}  // namespace
}  // namespace flexvi
