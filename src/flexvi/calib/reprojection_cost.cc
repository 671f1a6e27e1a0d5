#include "flexvi/calib/reprojection_cost.h"

#include <algorithm>
#include <cmath>

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>

namespace flexvi {

ViewReprojectionCost::ViewReprojectionCost(std::vector<Eigen::Vector3d> object_points,
                                           std::vector<Eigen::Vector2d> image_points,
                                           bool with_warp, const BoardExtent& extent,
                                           double aspect_ratio)
    : object_points_(std::move(object_points)),
      image_points_(std::move(image_points)),
      with_warp_(with_warp),
      aspect_ratio_(aspect_ratio) {
  set_num_residuals(2 * static_cast<int>(object_points_.size()));
  mutable_parameter_block_sizes()->push_back(kNumIntrinsics);
  mutable_parameter_block_sizes()->push_back(6);
  if (with_warp_) mutable_parameter_block_sizes()->push_back(2);
  for (const auto& p : object_points_) warp_basis_.push_back(extent.WarpBasis(p));
}

namespace {

Eigen::Matrix3d SkewOf(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

}  // namespace

bool ViewReprojectionCost::Evaluate(double const* const* parameters, double* residuals,
                                    double** jacobians) const {
  const double* in = parameters[0];
  const double* pose = parameters[1];
  const double w0 = with_warp_ ? parameters[2][0] : 0.0;
  const double w1 = with_warp_ ? parameters[2][1] : 0.0;
  const double fy = in[1];
  const double fx = aspect_ratio_ > 0 ? aspect_ratio_ * fy : in[0];
  const double k1 = in[4], k2 = in[5], p1 = in[6], p2 = in[7], k3 = in[8], k4 = in[9],
               k5 = in[10], k6 = in[11];

  const Eigen::Vector3d w(pose[0], pose[1], pose[2]);
  const Eigen::Vector3d t(pose[3], pose[4], pose[5]);
  Eigen::Matrix3d r;
  ceres::AngleAxisToRotationMatrix(w.data(), ceres::ColumnMajorAdapter3x3(r.data()));
  // d(R(w) P)/dw = -[R P]x J_l(w), with J_l the left Jacobian of SO(3).
  Eigen::Matrix3d left_jacobian = Eigen::Matrix3d::Identity();
  const bool want_pose_jacobian = jacobians && jacobians[1];
  if (want_pose_jacobian) {
    const double angle = w.norm();
    const Eigen::Matrix3d k = SkewOf(w);
    if (angle < 1e-8) {
      left_jacobian += 0.5 * k;
    } else {
      left_jacobian += (1 - std::cos(angle)) / (angle * angle) * k +
                       (angle - std::sin(angle)) / (angle * angle * angle) * k * k;
    }
  }

  const int n = static_cast<int>(object_points_.size());
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d pt = object_points_[i];
    pt.z() += w0 * warp_basis_[i].x() + w1 * warp_basis_[i].y();
    const Eigen::Vector3d rp = r * pt;
    const Eigen::Vector3d pc = rp + t;
    const double iz = 1.0 / pc.z();
    const double x = pc.x() * iz, y = pc.y() * iz;
    const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
    const double a = 1 + k1 * r2 + k2 * r4 + k3 * r6;
    const double ib = 1.0 / (1 + k4 * r2 + k5 * r4 + k6 * r6);
    const double radial = a * ib;
    const double xy2 = 2 * x * y;
    const double xd = x * radial + p1 * xy2 + p2 * (r2 + 2 * x * x);
    const double yd = y * radial + p1 * (r2 + 2 * y * y) + p2 * xy2;
    residuals[2 * i] = fx * xd + in[2] - image_points_[i].x();
    residuals[2 * i + 1] = fy * yd + in[3] - image_points_[i].y();
    if (!jacobians) continue;

    if (jacobians[0]) {
      double* ju = jacobians[0] + (2 * i) * kNumIntrinsics;
      double* jv = ju + kNumIntrinsics;
      std::fill(ju, ju + 2 * kNumIntrinsics, 0.0);
      if (aspect_ratio_ > 0) {
        ju[1] = aspect_ratio_ * xd;
      } else {
        ju[0] = xd;
      }
      jv[1] = yd;
      ju[2] = 1;
      jv[3] = 1;
      const double dk[6] = {r2 * ib, r4 * ib, r6 * ib, -radial * r2 * ib, -radial * r4 * ib,
                            -radial * r6 * ib};
      const int k_index[6] = {4, 5, 8, 9, 10, 11};
      for (int j = 0; j < 6; ++j) {
        ju[k_index[j]] = fx * x * dk[j];
        jv[k_index[j]] = fy * y * dk[j];
      }
      ju[6] = fx * xy2;
      ju[7] = fx * (r2 + 2 * x * x);
      jv[6] = fy * (r2 + 2 * y * y);
      jv[7] = fy * xy2;
    }
    const bool want_warp = with_warp_ && jacobians[2];
    if (!want_pose_jacobian && !want_warp) continue;
    // d(radial)/d(r2), then d(pixel)/d(x, y), then d(x, y)/d(pc).
    const double da = k1 + 2 * k2 * r2 + 3 * k3 * r4;
    const double db = k4 + 2 * k5 * r2 + 3 * k6 * r4;
    const double drad = (da - radial * db) * ib;
    const double dxd_dx = radial + 2 * x * x * drad + 2 * p1 * y + 6 * p2 * x;
    const double dxd_dy = 2 * x * y * drad + 2 * p1 * x + 2 * p2 * y;
    const double dyd_dx = 2 * x * y * drad + 2 * p1 * x + 2 * p2 * y;
    const double dyd_dy = radial + 2 * y * y * drad + 6 * p1 * y + 2 * p2 * x;
    Eigen::Matrix<double, 2, 3> m;
    const double ux = fx * dxd_dx, uy = fx * dxd_dy, vx = fy * dyd_dx, vy = fy * dyd_dy;
    m << ux * iz, uy * iz, -(ux * x + uy * y) * iz, vx * iz, vy * iz, -(vx * x + vy * y) * iz;
    if (want_pose_jacobian) {
      const Eigen::Matrix<double, 2, 3> drot = -m * SkewOf(rp) * left_jacobian;
      double* j = jacobians[1] + (2 * i) * 6;
      for (int c = 0; c < 3; ++c) {
        j[c] = drot(0, c);
        j[6 + c] = drot(1, c);
        j[3 + c] = m(0, c);
        j[9 + c] = m(1, c);
      }
    }
    if (want_warp) {
      const Eigen::Vector2d dz = m * r.col(2);
      double* j = jacobians[2] + (2 * i) * 2;
      j[0] = dz.x() * warp_basis_[i].x();
      j[1] = dz.x() * warp_basis_[i].y();
      j[2] = dz.y() * warp_basis_[i].x();
      j[3] = dz.y() * warp_basis_[i].y();
    }
  }
  return true;
}

template <typename T>
bool PointReprojectionError::operator()(const T* intrinsics, const T* pose, const T* warp,
                                        T* residual) const {
  T p[3] = {T(object_point_.x()), T(object_point_.y()),
            T(object_point_.z()) + warp[0] * warp_basis_.x() + warp[1] * warp_basis_.y()};
  T pc[3];
  ceres::AngleAxisRotatePoint(pose, p, pc);
  for (int i = 0; i < 3; ++i) pc[i] += pose[3 + i];
  T pixel[2];
  ProjectToPixel(intrinsics, pc, pixel);
  residual[0] = pixel[0] - observed_.x();
  residual[1] = pixel[1] - observed_.y();
  return true;
}

ceres::CostFunction* PointReprojectionError::Create(const Eigen::Vector3d& object_point,
                                                    const Eigen::Vector2d& observed,
                                                    const Eigen::Vector2d& warp_basis) {
  return new ceres::AutoDiffCostFunction<PointReprojectionError, 2, kNumIntrinsics, 6, 2>(
      new PointReprojectionError(object_point, observed, warp_basis));
}

}  // namespace flexvi
