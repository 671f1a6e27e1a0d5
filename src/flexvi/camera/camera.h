// Pinhole camera with OpenCV's distortion model.
//
// Intrinsic parameters are stored in one array of kNumIntrinsics doubles:
//   [fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, k5, k6]
// so that entries 4.. are OpenCV's distortion vector in OpenCV's order. The default
// model uses (k1, k2, p1, p2, k3); the rational model adds k4..k6. Pixel coordinates
// follow OpenCV: the centre of the top-left pixel is (0, 0).
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace flexvi {

constexpr int kNumIntrinsics = 12;

enum class DistortionModel {
  kOpenCV5,   // k1 k2 p1 p2 k3 ("plumb_bob" in ROS)
  kRational8  // k1 k2 p1 p2 k3 k4 k5 k6 ("rational_polynomial" in ROS)
};

int NumDistortionCoefficients(DistortionModel model);
std::string DistortionModelName(DistortionModel model);

// Projects a point in the camera frame to pixels: the same arithmetic as
// cv::projectPoints, templated so that Ceres can differentiate it.
template <typename T>
inline void ProjectToPixel(const T* intrinsics, const T* p_camera, T* pixel) {
  const T x = p_camera[0] / p_camera[2];
  const T y = p_camera[1] / p_camera[2];
  const T& fx = intrinsics[0];
  const T& fy = intrinsics[1];
  const T& cx = intrinsics[2];
  const T& cy = intrinsics[3];
  const T& k1 = intrinsics[4];
  const T& k2 = intrinsics[5];
  const T& p1 = intrinsics[6];
  const T& p2 = intrinsics[7];
  const T& k3 = intrinsics[8];
  const T& k4 = intrinsics[9];
  const T& k5 = intrinsics[10];
  const T& k6 = intrinsics[11];
  const T r2 = x * x + y * y;
  const T r4 = r2 * r2;
  const T r6 = r4 * r2;
  const T radial = (T(1) + k1 * r2 + k2 * r4 + k3 * r6) / (T(1) + k4 * r2 + k5 * r4 + k6 * r6);
  const T xy2 = T(2) * x * y;
  const T xd = x * radial + p1 * xy2 + p2 * (r2 + T(2) * x * x);
  const T yd = y * radial + p1 * (r2 + T(2) * y * y) + p2 * xy2;
  pixel[0] = fx * xd + cx;
  pixel[1] = fy * yd + cy;
}

class Camera {
 public:
  Camera() { params_.fill(0.0); }
  Camera(int width, int height, DistortionModel model, const std::array<double, kNumIntrinsics>& params)
      : width_(width), height_(height), model_(model), params_(params) {}
  // From a 3x3 camera matrix and an OpenCV distortion vector of 4, 5 or 8 entries
  // (more than 5 selects the rational model).
  static Camera FromOpenCV(int width, int height, const Eigen::Matrix3d& camera_matrix,
                           const std::vector<double>& distortion);

  int width() const { return width_; }
  int height() const { return height_; }
  DistortionModel model() const { return model_; }
  const std::array<double, kNumIntrinsics>& params() const { return params_; }
  std::array<double, kNumIntrinsics>& mutable_params() { return params_; }
  double fx() const { return params_[0]; }
  double fy() const { return params_[1]; }
  double cx() const { return params_[2]; }
  double cy() const { return params_[3]; }

  Eigen::Matrix3d CameraMatrix() const;
  // OpenCV's distortion vector: 5 or 8 entries depending on the model.
  std::vector<double> Distortion() const;

  Eigen::Vector2d Project(const Eigen::Vector3d& p_camera) const;
  // Inverse of the distortion: the normalised image point (x, y) with z = 1 whose
  // projection is `pixel`, by Newton iterations. Throws flexvi::Error when it does not
  // converge (a pixel outside the region where the distortion is invertible).
  Eigen::Vector2d Unproject(const Eigen::Vector2d& pixel) const;

 private:
  int width_ = 0;
  int height_ = 0;
  DistortionModel model_ = DistortionModel::kOpenCV5;
  std::array<double, kNumIntrinsics> params_;
};

}  // namespace flexvi
