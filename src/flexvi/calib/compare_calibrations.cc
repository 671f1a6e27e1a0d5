#include "flexvi/calib/compare_calibrations.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "flexvi/core/error.h"

namespace flexvi {

namespace {

bool UnitRay(const Camera& c, const Eigen::Vector2d& q, Eigen::Vector3d* ray) {
  try {
    const Eigen::Vector2d xy = c.Unproject(q);
    if (!xy.allFinite()) return false;
    *ray = Eigen::Vector3d(xy.x(), xy.y(), 1).normalized();
    // Unprojection is by Newton iterations: keep only pixels that it inverts.
    return (c.Project(*ray) - q).norm() < 1e-3;
  } catch (const Error&) {
    return false;
  }
}

double AngleDeg(const Eigen::Matrix3d& r) {
  return Eigen::AngleAxisd(Eigen::Quaterniond(r).normalized()).angle() * 180 / M_PI;
}

// R minimising sum |R x_i - y_i|^2 over unit vectors (Kabsch).
Eigen::Matrix3d FitRotation(const std::vector<Eigen::Vector3d>& x, const std::vector<Eigen::Vector3d>& y) {
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < x.size(); ++i) h += y[i] * x[i].transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

}  // namespace

void CameraCompareOptions::Check() const {
  Require(grid_columns >= 4 && grid_columns <= 1000, "the comparison grid must have 4..1000 columns");
  Require(std::isfinite(fit_radius_px) && fit_radius_px >= 0, "the fit radius must be 0 or positive");
}

ProjectionDifference CompareCameras(const Camera& a, const Camera& b, const CameraCompareOptions& o,
                                    const Eigen::Matrix3d& R_b_a_given) {
  o.Check();
  Require(a.width() == b.width() && a.height() == b.height(),
          "the cameras have different image sizes (" + std::to_string(a.width()) + "x" + std::to_string(a.height()) +
              " and " + std::to_string(b.width()) + "x" + std::to_string(b.height()) +
              "): compare calibrations of one camera");
  const int cols = o.grid_columns;
  const int rows = std::max(2, static_cast<int>(std::lround(o.grid_columns * double(a.height()) / a.width())));
  std::vector<Eigen::Vector2d> pixels;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      pixels.emplace_back((c + 0.5) * a.width() / cols, (r + 0.5) * a.height() / rows);
  ProjectionDifference out = CompareCamerasAt(a, b, pixels, o, R_b_a_given);
  out.cols = cols;
  out.rows = rows;
  return out;
}

ProjectionDifference CompareCamerasAt(const Camera& a, const Camera& b, const std::vector<Eigen::Vector2d>& pixels,
                                      const CameraCompareOptions& o, const Eigen::Matrix3d& R_b_a_given) {
  o.Check();
  Require(a.width() == b.width() && a.height() == b.height(),
          "the cameras have different image sizes (" + std::to_string(a.width()) + "x" + std::to_string(a.height()) +
              " and " + std::to_string(b.width()) + "x" + std::to_string(b.height()) +
              "): compare calibrations of one camera");
  ProjectionDifference out;
  out.pixels = pixels;
  const int n = static_cast<int>(pixels.size());
  std::vector<Eigen::Vector3d> ra(n), rb(n);
  std::vector<char> ok(n, 0);
  std::vector<Eigen::Vector3d> fit_a, fit_b;
  const Eigen::Vector2d centre(a.width() / 2.0, a.height() / 2.0);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d& q = pixels[i];
    ok[i] = UnitRay(a, q, &ra[i]) && UnitRay(b, q, &rb[i]);
    if (ok[i] && (o.fit_radius_px == 0 || (q - centre).norm() <= o.fit_radius_px)) {
      fit_a.push_back(R_b_a_given * ra[i]);
      fit_b.push_back(rb[i]);
    }
  }
  Require(fit_a.size() >= 3, "fewer than 3 pixels compared unproject with both cameras (within the fit "
                             "radius): the cameras cannot be compared");
  const Eigen::Matrix3d extra = o.fit_rotation ? FitRotation(fit_a, fit_b) : Eigen::Matrix3d::Identity();
  out.R_b_a = extra * R_b_a_given;
  out.rotation_deg = AngleDeg(extra);
  std::vector<double> d;
  double sum = 0, sum_sq = 0, sum_u = 0;
  out.difference_px.assign(n, NAN);
  for (int i = 0; i < n; ++i) {
    if (!ok[i]) continue;
    const Eigen::Vector3d p = out.R_b_a * ra[i];
    if (p.z() <= 0) continue;
    const double e = (b.Project(p) - out.pixels[i]).norm();
    const Eigen::Vector3d pu = R_b_a_given * ra[i];
    const double eu = pu.z() > 0 ? (b.Project(pu) - out.pixels[i]).norm() : NAN;
    out.difference_px[i] = e;
    d.push_back(e);
    sum += e;
    sum_sq += e * e;
    out.max_px = std::max(out.max_px, e);
    if (std::isfinite(eu)) {
      sum_u += eu;
      out.max_px_uncompensated = std::max(out.max_px_uncompensated, eu);
    }
  }
  out.pixels_compared = static_cast<int>(d.size());
  Require(!d.empty(), "no pixel of the grid projects with both cameras");
  out.mean_px = sum / d.size();
  out.rms_px = std::sqrt(sum_sq / d.size());
  out.mean_px_uncompensated = sum_u / d.size();
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  out.median_px = d[d.size() / 2];
  return out;
}

StereoDifference CompareStereoRigs(const StereoRig& a, const StereoRig& b, const CameraCompareOptions& o) {
  StereoDifference out;
  const Eigen::Vector3d ta = a.T_right_left.translation(), tb = b.T_right_left.translation();
  out.baseline_a = ta.norm();
  out.baseline_b = tb.norm();
  out.translation_difference = tb - ta;
  out.rotation_deg = AngleDeg(b.T_right_left.RotationMatrix() * a.T_right_left.RotationMatrix().transpose());
  out.translation_direction_deg =
      std::acos(std::clamp(ta.normalized().dot(tb.normalized()), -1.0, 1.0)) * 180 / M_PI;
  out.left = CompareCameras(a.left, b.left, o);
  // Right cameras: a ray in A's right frame, to A's left frame, to B's right frame.
  const Eigen::Matrix3d given = b.T_right_left.RotationMatrix() * a.T_right_left.RotationMatrix().transpose();
  out.right = CompareCameras(a.right, b.right, o, given);
  const StereoRectification rect_a = Rectify(a), rect_b = Rectify(b);
  double sum = 0, sum_dy = 0;
  int count = 0;
  const auto shifts = [&](const Camera& ca, const Camera& cb, const Eigen::Matrix3d& ra, const Eigen::Matrix3d& rb,
                          const Eigen::Matrix<double, 3, 4>& pa, const Eigen::Matrix<double, 3, 4>& pb,
                          const ProjectionDifference& grid, std::vector<Eigen::Vector2d>* shift) {
    for (const auto& q : grid.pixels) {
      Eigen::Vector3d va, vb;
      if (!UnitRay(ca, q, &va) || !UnitRay(cb, q, &vb)) {
        shift->push_back(Eigen::Vector2d(NAN, NAN));
        continue;
      }
      const Eigen::Vector3d ha = pa.leftCols<3>() * (ra * va), hb = pb.leftCols<3>() * (rb * vb);
      if (ha.z() <= 0 || hb.z() <= 0) {
        shift->push_back(Eigen::Vector2d(NAN, NAN));
        continue;
      }
      const Eigen::Vector2d s = hb.hnormalized() - ha.hnormalized();
      shift->push_back(s);
      sum += s.norm();
      sum_dy += std::abs(s.y());
      out.rectified_max_px = std::max(out.rectified_max_px, s.norm());
      out.rectified_max_abs_dy_px = std::max(out.rectified_max_abs_dy_px, std::abs(s.y()));
      ++count;
    }
  };
  shifts(a.left, b.left, rect_a.R1, rect_b.R1, rect_a.P1, rect_b.P1, out.left, &out.rectified_left_shift);
  shifts(a.right, b.right, rect_a.R2, rect_b.R2, rect_a.P2, rect_b.P2, out.right, &out.rectified_right_shift);
  if (count) {
    out.rectified_mean_px = sum / count;
    out.rectified_mean_abs_dy_px = sum_dy / count;
  }
  return out;
}

}  // namespace flexvi
