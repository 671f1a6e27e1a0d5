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
    : image_(grey), options_(options) {
  options_.Check();
  Require(grey.channels() == 1 && (grey.depth() == CV_8U || grey.depth() == CV_32F),
          "symmetric corner refinement needs a one-channel 8-bit or float image");
}

bool SymmetricCornerRefiner::Refine(cv::Point2f* corner, int h) const {
  if (h < 2) return false;
  // Work on a float patch around the start, large enough for every step allowed: the
  // whole image in float with its gradients would cost more than the refinement.
  const int margin = h + static_cast<int>(std::ceil(options_.max_shift_px)) + 2;
  const int x0 = static_cast<int>(std::floor(corner->x)) - margin, y0 = static_cast<int>(std::floor(corner->y)) - margin;
  const cv::Rect box(x0, y0, 2 * margin + 2, 2 * margin + 2);
  if (box.x < 0 || box.y < 0 || box.br().x > image_.cols || box.br().y > image_.rows) return false;
  cv::Mat patch, gx, gy;
  image_(box).convertTo(patch, CV_32F);
  // Central differences, the gradient that matches bilinear sampling.
  cv::Sobel(patch, gx, CV_32F, 1, 0, 1, 0.5);
  cv::Sobel(patch, gy, CV_32F, 0, 1, 1, 0.5);
  // Gaussian weights (sigma h / 2) of each pair of opposite offsets +-d, listed once.
  std::vector<Eigen::Vector3d> offsets;  // dx, dy, weight
  const double sigma = 0.5 * h;
  for (int dyi = -h; dyi <= h; ++dyi)
    for (int dxi = 0; dxi <= h; ++dxi)
      if (dxi > 0 || dyi > 0)
        offsets.emplace_back(dxi, dyi, std::exp(-(dxi * dxi + dyi * dyi) / (2 * sigma * sigma)));
  const Eigen::Vector2d origin(x0, y0);
  Eigen::Vector2d q = Eigen::Vector2d(corner->x, corner->y) - origin;  // patch coordinates
  const Eigen::Vector2d start = q;
  for (int it = 0; it < options_.max_iterations; ++it) {
    // Unknowns: the corner's step (2) and the lighting gradient g (2, linear: solved anew).
    Eigen::Matrix4d jtj = Eigen::Matrix4d::Zero();
    Eigen::Vector4d jtr = Eigen::Vector4d::Zero();
    for (const auto& o : offsets) {
      double a, ax, ay, b, bx, by;
      if (!Sample(patch, gx, gy, q.x() + o.x(), q.y() + o.y(), &a, &ax, &ay) ||
          !Sample(patch, gx, gy, q.x() - o.x(), q.y() - o.y(), &b, &bx, &by))
        return false;
      const Eigen::Vector4d j(ax - bx, ay - by, -2.0 * o.x(), -2.0 * o.y());
      jtj.selfadjointView<Eigen::Lower>().rankUpdate(j, o.z());
      jtr += o.z() * (a - b) * j;
    }
    jtj = jtj.selfadjointView<Eigen::Lower>();
    const Eigen::Vector4d delta = jtj.ldlt().solve(-jtr);
    if (!delta.allFinite()) return false;
    q += delta.head<2>();
    if ((q - start).norm() > options_.max_shift_px) return false;
    if (delta.head<2>().norm() < options_.stop_step_px) break;
  }
  const Eigen::Vector2d refined = q + origin;
  *corner = cv::Point2f(static_cast<float>(refined.x()), static_cast<float>(refined.y()));
  return true;
}

}  // namespace flexvi
