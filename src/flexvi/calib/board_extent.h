// The board's bow (the "board warp" of mono and stereo calibration): a target that is not
// flat is modelled as z = w0 (1 - xn^2) + w1 (1 - yn^2) (target unit, z into the board),
// where xn, yn run over [-1, 1] across the target's points. One implementation for the
// solvers' costs, their residuals and the reports.
#pragma once

#include <algorithm>

#include <Eigen/Core>

namespace flexvi {

struct BoardExtent {
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;
  // An empty extent, which Include() grows.
  static BoardExtent Empty() { return {1e300, -1e300, 1e300, -1e300}; }
  void Include(const Eigen::Vector3d& p) {
    x_min = std::min(x_min, p.x()), x_max = std::max(x_max, p.x());
    y_min = std::min(y_min, p.y()), y_max = std::max(y_max, p.y());
  }
  // The points span an area (else there is no bow to fit).
  bool Spans() const { return x_max > x_min && y_max > y_min; }
  // Normalised coordinates in [-1, 1].
  double Xn(double x) const { return 2 * (x - x_min) / (x_max - x_min) - 1; }
  double Yn(double y) const { return 2 * (y - y_min) / (y_max - y_min) - 1; }
  // The bow's basis at a target point: z = w0 b0 + w1 b1.
  Eigen::Vector2d WarpBasis(const Eigen::Vector3d& p) const {
    const double xn = Xn(p.x()), yn = Yn(p.y());
    return {1 - xn * xn, 1 - yn * yn};
  }
  // The target point moved along z by the bow `w` = (w0, w1).
  Eigen::Vector3d Warped(const Eigen::Vector3d& p, const Eigen::Vector2d& w) const {
    const Eigen::Vector2d b = WarpBasis(p);
    Eigen::Vector3d q = p;
    q.z() += w.x() * b.x() + w.y() * b.y();
    return q;
  }
};

}  // namespace flexvi
