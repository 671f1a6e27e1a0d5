#include "flexvi/camera/camera.h"

#include <ceres/jet.h>

#include <Eigen/LU>

#include "flexvi/core/error.h"

namespace flexvi {

int NumDistortionCoefficients(DistortionModel model) {
  return model == DistortionModel::kRational8 ? 8 : 5;
}

std::string DistortionModelName(DistortionModel model) {
  return model == DistortionModel::kRational8 ? "rational_polynomial" : "plumb_bob";
}

Camera Camera::FromOpenCV(int width, int height, const Eigen::Matrix3d& k,
                          const std::vector<double>& distortion) {
  Require(distortion.size() == 4 || distortion.size() == 5 || distortion.size() == 8,
          "distortion must have 4, 5 or 8 coefficients (OpenCV order k1 k2 p1 p2 [k3 [k4 k5 k6]])");
  Require(k.allFinite() && k(0, 0) > 0 && k(1, 1) > 0,
          "camera matrix has a non-positive or non-finite focal length");
  std::array<double, kNumIntrinsics> p{};
  p[0] = k(0, 0);
  p[1] = k(1, 1);
  p[2] = k(0, 2);
  p[3] = k(1, 2);
  for (size_t i = 0; i < distortion.size(); ++i) p[4 + i] = distortion[i];
  return Camera(width, height,
                distortion.size() > 5 ? DistortionModel::kRational8 : DistortionModel::kOpenCV5, p);
}

Eigen::Matrix3d Camera::CameraMatrix() const {
  Eigen::Matrix3d k;
  k << fx(), 0, cx(), 0, fy(), cy(), 0, 0, 1;
  return k;
}

std::vector<double> Camera::Distortion() const {
  const int n = NumDistortionCoefficients(model_);
  return std::vector<double>(params_.begin() + 4, params_.begin() + 4 + n);
}

Eigen::Vector2d Camera::Project(const Eigen::Vector3d& p) const {
  Eigen::Vector2d pixel;
  ProjectToPixel(params_.data(), p.data(), pixel.data());
  return pixel;
}

Eigen::Vector2d Camera::Unproject(const Eigen::Vector2d& pixel) const {
  using Jet = ceres::Jet<double, 2>;
  // Start from the undistorted pinhole inverse.
  Eigen::Vector2d xy((pixel.x() - cx()) / fx(), (pixel.y() - cy()) / fy());
  for (int iter = 0; iter < 50; ++iter) {
    Jet point[3] = {Jet(xy.x(), 0), Jet(xy.y(), 1), Jet(1.0)};
    Jet params[kNumIntrinsics];
    for (int i = 0; i < kNumIntrinsics; ++i) params[i] = Jet(params_[i]);
    Jet projected[2];
    ProjectToPixel(params, point, projected);
    const Eigen::Vector2d r(projected[0].a - pixel.x(), projected[1].a - pixel.y());
    if (r.norm() < 1e-10) return xy;
    Eigen::Matrix2d j;
    j.row(0) = projected[0].v.transpose();
    j.row(1) = projected[1].v.transpose();
    xy -= j.lu().solve(r);
    Require(xy.allFinite(), "undistortion diverged: the pixel is outside the lens model's range");
  }
  Eigen::Vector2d check = Project(Eigen::Vector3d(xy.x(), xy.y(), 1.0));
  Require((check - pixel).norm() < 1e-6,
          "undistortion did not converge: the pixel is outside the lens model's range");
  return xy;
}

}  // namespace flexvi
