#include "flexvi/target/symmetric_corner.h"

#include <cmath>
#include <cstdint>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "flexvi/core/error.h"

namespace flexvi {

void SymmetricCornerOptions::Check() const {
  Require(max_shift_px > 0 && max_iterations >= 1 && stop_step_px > 0,
          "symmetric corner refinement needs a positive shift limit, step and iteration count");
}

SymmetricCornerRefiner::SymmetricCornerRefiner(const cv::Mat& grey, const SymmetricCornerOptions& options)
    : image_(grey), options_(options) {
  options_.Check();
  Require(grey.channels() == 1 && (grey.depth() == CV_8U || grey.depth() == CV_32F),
          "symmetric corner refinement needs a one-channel 8-bit or float image");
}

const SymmetricCornerRefiner::Window& SymmetricCornerRefiner::WindowFor(int h) const {
  if (static_cast<int>(windows_.size()) <= h) windows_.resize(h + 1);
  Window& win = windows_[h];
  if (!win.w.empty()) return win;
  // Gaussian weights (sigma h / 2) of each pair of opposite offsets +-d, listed once.
  const double sigma = 0.5 * h;
  const int side = 2 * h + 3;
  for (int dy = 0; dy <= h; ++dy)
    for (int dx = -h; dx <= h; ++dx) {
      if (dy == 0 && dx <= 0) continue;
      const double w = std::exp(-(dx * dx + dy * dy) / (2 * sigma * sigma));
      win.w.push_back(static_cast<float>(w));
      win.wu.push_back(static_cast<float>(w * dx));
      win.wv.push_back(static_cast<float>(w * dy));
      win.index.push_back((dy + h + 1) * side + dx + h + 1);
      win.suu += w * dx * dx;
      win.suv += w * dx * dy;
      win.svv += w * dy * dy;
    }
  return win;
}

bool SymmetricCornerRefiner::Refine(cv::Point2f* corner, int h) const {
  if (h < 2) return false;
  // Work on a float patch around the start, large enough for every step allowed.
  const int margin = h + static_cast<int>(std::ceil(options_.max_shift_px)) + 2;
  const int x0 = static_cast<int>(std::floor(corner->x)) - margin, y0 = static_cast<int>(std::floor(corner->y)) - margin;
  const int ps = 2 * margin + 2;  // patch side
  if (x0 < 0 || y0 < 0 || x0 + ps > image_.cols || y0 + ps > image_.rows) return false;
  patch_.resize(static_cast<size_t>(ps) * ps);
  for (int y = 0; y < ps; ++y) {
    float* out = patch_.data() + static_cast<size_t>(y) * ps;
    if (image_.depth() == CV_8U) {
      const uint8_t* in = image_.ptr<uint8_t>(y0 + y) + x0;
      for (int x = 0; x < ps; ++x) out[x] = in[x];
    } else {
      const float* in = image_.ptr<float>(y0 + y) + x0;
      for (int x = 0; x < ps; ++x) out[x] = in[x];
    }
  }
  const Window& win = WindowFor(h);
  const int n = static_cast<int>(win.w.size());
  const int side = 2 * h + 3, cells = side * side;
  grid_b_.resize(cells);
  grid_s_.resize(cells);
  grid_d_.resize(cells);
  jx_.resize(n);
  jy_.resize(n);
  r_.resize(n);
  using MapF = Eigen::Map<const Eigen::ArrayXf>;
  const MapF w(win.w.data(), n), wu(win.wu.data(), n), wv(win.wv.data(), n);
  const Eigen::Vector2d origin(x0, y0);
  Eigen::Vector2d q = Eigen::Vector2d(corner->x, corner->y) - origin;  // patch coordinates
  const Eigen::Vector2d start = q;
  for (int it = 0; it < options_.max_iterations; ++it) {
    // The image at q + d for every integer offset d of the grid: one bilinear interpolation
    // whose weights are the same for all d (q's fractional part).
    const int ix = static_cast<int>(std::floor(q.x())), iy = static_cast<int>(std::floor(q.y()));
    if (ix - h - 1 < 0 || iy - h - 1 < 0 || ix + h + 2 >= ps || iy + h + 2 >= ps) return false;
    const float fx = static_cast<float>(q.x() - ix), fy = static_cast<float>(q.y() - iy);
    const float c00 = (1 - fx) * (1 - fy), c01 = fx * (1 - fy), c10 = (1 - fx) * fy, c11 = fx * fy;
    for (int v = 0; v < side; ++v) {
      const float* r0 = patch_.data() + static_cast<size_t>(iy - h - 1 + v) * ps + (ix - h - 1);
      const float* r1 = r0 + ps;
      float* b = grid_b_.data() + v * side;
      for (int u = 0; u < side; ++u) b[u] = c00 * r0[u] + c01 * r0[u + 1] + c10 * r1[u] + c11 * r1[u + 1];
    }
    // S(d) = I(q + d) + I(q - d), D(d) = I(q + d) - I(q - d): the residual is D, and the
    // derivative of D with respect to q is the gradient of S (central differences).
    const float* b = grid_b_.data();
    for (int k = 0; k < cells; ++k) {
      grid_s_[k] = b[k] + b[cells - 1 - k];
      grid_d_[k] = b[k] - b[cells - 1 - k];
    }
    for (int k = 0; k < n; ++k) {
      const int i = win.index[k];
      jx_[k] = 0.5f * (grid_s_[i + 1] - grid_s_[i - 1]);
      jy_[k] = 0.5f * (grid_s_[i + side] - grid_s_[i - side]);
      r_[k] = grid_d_[i];
    }
    // Unknowns: the corner's step (2) and the lighting gradient g (2, linear: solved anew);
    // the Jacobian row of offset d is (dD/dqx, dD/dqy, -2 dx, -2 dy).
    const MapF jx(jx_.data(), n), jy(jy_.data(), n), r(r_.data(), n);
    const Eigen::ArrayXf wjx = w * jx, wjy = w * jy;
    const double sxx = (wjx * jx).sum(), sxy = (wjx * jy).sum(), syy = (wjy * jy).sum();
    const double sxu = (wu * jx).sum(), sxv = (wv * jx).sum(), syu = (wu * jy).sum(), syv = (wv * jy).sum();
    Eigen::Matrix4d jtj;
    jtj << sxx, sxy, -2 * sxu, -2 * sxv,  //
        sxy, syy, -2 * syu, -2 * syv,     //
        -2 * sxu, -2 * syu, 4 * win.suu, 4 * win.suv,  //
        -2 * sxv, -2 * syv, 4 * win.suv, 4 * win.svv;
    const Eigen::Vector4d jtr((wjx * r).sum(), (wjy * r).sum(), -2.0 * (wu * r).sum(), -2.0 * (wv * r).sum());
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
