#include "flexvi/target/symmetric_corner.h"

#include <cmath>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "flexvi/core/error.h"

namespace flexvi {

void SymmetricCornerOptions::Check() const {
  Require(max_shift_px > 0 && max_iterations >= 1 && stop_step_px > 0,
          "symmetric corner refinement needs a positive shift limit, step and iteration count");
}

namespace {

// Bilinear sample of a float image and its gradient images; false outside.
bool Sample(const cv::Mat& img, const cv::Mat& gx, const cv::Mat& gy, double x, double y, double* v,
            double* dx, double* dy) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= img.cols || y0 + 1 >= img.rows) return false;
  const double ax = x - x0, ay = y - y0;
  auto bil = [&](const cv::Mat& m) {
    const float* r0 = m.ptr<float>(y0);
    const float* r1 = m.ptr<float>(y0 + 1);
    return (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x0 + 1]) + ay * ((1 - ax) * r1[x0] + ax * r1[x0 + 1]);
  };
  *v = bil(img);
  *dx = bil(gx);
  *dy = bil(gy);
  return true;
}

}  // namespace

SymmetricCornerRefiner::SymmetricCornerRefiner(const cv::Mat& grey, const SymmetricCornerOptions& options)
    : options_(options) {
  options_.Check();
  grey.convertTo(image_, CV_32F);
  // Central differences, the gradient that matches bilinear sampling.
  cv::Sobel(image_, gx_, CV_32F, 1, 0, 1, 0.5);
  cv::Sobel(image_, gy_, CV_32F, 0, 1, 1, 0.5);
}

bool SymmetricCornerRefiner::Refine(cv::Point2f* corner, int h) const {
  if (h < 2) return false;
  const double sigma = 0.5 * h;
  Eigen::Vector2d q(corner->x, corner->y);
  const Eigen::Vector2d start = q;
  for (int it = 0; it < options_.max_iterations; ++it) {
    // Unknowns: the corner's step (2) and the lighting gradient g (2, linear: solved anew).
    Eigen::Matrix4d jtj = Eigen::Matrix4d::Zero();
    Eigen::Vector4d jtr = Eigen::Vector4d::Zero();
    for (int dyi = -h; dyi <= h; ++dyi)
      for (int dxi = 0; dxi <= h; ++dxi) {
        if (dxi == 0 && dyi <= 0) continue;  // each pair +-d once
        const double w = std::exp(-(dxi * dxi + dyi * dyi) / (2 * sigma * sigma));
        double a, ax, ay, b, bx, by;
        if (!Sample(image_, gx_, gy_, q.x() + dxi, q.y() + dyi, &a, &ax, &ay) ||
            !Sample(image_, gx_, gy_, q.x() - dxi, q.y() - dyi, &b, &bx, &by))
          return false;
        const Eigen::Vector4d j(ax - bx, ay - by, -2.0 * dxi, -2.0 * dyi);
        jtj += w * j * j.transpose();
        jtr += w * j * (a - b);
      }
    const Eigen::Vector4d delta = jtj.ldlt().solve(-jtr);
    if (!delta.allFinite()) return false;
    q += delta.head<2>();
    if ((q - start).norm() > options_.max_shift_px) return false;
    if (delta.head<2>().norm() < options_.stop_step_px) break;
  }
  *corner = cv::Point2f(static_cast<float>(q.x()), static_cast<float>(q.y()));
  return true;
}

}  // namespace flexvi
