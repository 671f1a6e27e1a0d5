#include "flexvi/calib/stereo_geometry.h"
#include "flexvi/calib/target_pose.h"

#include <algorithm>
#include <cmath>

#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

namespace flexvi {

Eigen::Vector3d Triangulate(const StereoRig& rig, const Eigen::Vector2d& left_px,
                            const Eigen::Vector2d& right_px, double* epipolar_px) {
  const Eigen::Vector2d l = rig.left.Unproject(left_px), r = rig.right.Unproject(right_px);
  Eigen::Matrix<double, 3, 4> p1 = Eigen::Matrix<double, 3, 4>::Zero(), p2;
  p1.leftCols<3>().setIdentity();
  p2.leftCols<3>() = rig.T_right_left.RotationMatrix();
  p2.col(3) = rig.T_right_left.translation();
  Eigen::Matrix4d a;
  a.row(0) = l.x() * p1.row(2) - p1.row(0);
  a.row(1) = l.y() * p1.row(2) - p1.row(1);
  a.row(2) = r.x() * p2.row(2) - p2.row(0);
  a.row(3) = r.y() * p2.row(2) - p2.row(1);
  Eigen::JacobiSVD<Eigen::Matrix4d> svd(a, Eigen::ComputeFullV);
  const Eigen::Vector4d x = svd.matrixV().col(3);
  if (epipolar_px) {
    const Eigen::Vector3d line = EssentialMatrix(rig.T_right_left) * Eigen::Vector3d(l.x(), l.y(), 1);
    *epipolar_px = std::abs(Eigen::Vector3d(r.x(), r.y(), 1).dot(line)) / line.head<2>().norm() *
                   0.5 * (rig.right.fx() + rig.right.fy());
  }
  return x.head<3>() / x[3];
}

bool AtFiniteDepthInFront(const StereoRig& rig, const Eigen::Vector2d& left_px,
                          const Eigen::Vector2d& right_px, const Eigen::Vector3d& point) {
  if (!point.allFinite()) return false;
  const Eigen::Vector2d l = rig.left.Unproject(left_px),
                        r = rig.right.Unproject(right_px);
  const Eigen::Matrix3d R = rig.T_right_left.RotationMatrix();
  const Eigen::Vector3d left_ray(l.x(), l.y(), 1),
      right_ray = R.transpose() * Eigen::Vector3d(r.x(), r.y(), 1);
  const double parallax =
      std::atan2(left_ray.cross(right_ray).norm(), left_ray.dot(right_ray));
  const Eigen::Vector3d in_right = R * point + rig.T_right_left.translation();
  return std::isfinite(parallax) && parallax >= 1e-9 && point.z() > 0 && in_right.z() > 0;
}

double SmallestPointDistance(const std::vector<Eigen::Vector3d>& points) {
  double spacing = 1e300;
  for (size_t a = 0; a < points.size(); ++a)
    for (size_t b = a + 1; b < points.size(); ++b) spacing = std::min(spacing, (points[a] - points[b]).norm());
  return spacing;
}

std::vector<std::pair<int, int>> TargetNeighbourPairs(const std::vector<Eigen::Vector3d>& points, double spacing) {
  std::vector<std::pair<int, int>> out;
  for (size_t a = 0; a < points.size(); ++a)
    for (size_t b = a + 1; b < points.size(); ++b)
      if (std::abs((points[a] - points[b]).norm() - spacing) < spacing * 1e-6)
        out.emplace_back(static_cast<int>(a), static_cast<int>(b));
  return out;
}

std::vector<std::pair<int, int>> TargetNeighbourPairs(const std::vector<Eigen::Vector3d>& points) {
  return TargetNeighbourPairs(points, SmallestPointDistance(points));
}

bool RightNumberingReversed(const Camera& left, const Camera& right, const Rigid3& T_right_left,
                            const StereoPairObservations& pair) {
  const std::vector<Eigen::Vector2d> reversed(pair.right_points.rbegin(), pair.right_points.rend());
  return EpipolarRms(left, right, T_right_left, pair.left_points, reversed) <
         EpipolarRms(left, right, T_right_left, pair.left_points, pair.right_points);
}

std::vector<double> NeighbourDistanceErrors(const StereoRig& rig, const Rigid3& T_left_target,
                                            const std::vector<Eigen::Vector3d>& object_points,
                                            const std::vector<Eigen::Vector2d>& left_points,
                                            const std::vector<Eigen::Vector2d>& right_points,
                                            const std::vector<std::pair<int, int>>& neighbours) {
  std::vector<Eigen::Vector3d> points(object_points.size());
  std::vector<char> done(object_points.size(), 0);
  auto point = [&](int i) -> const Eigen::Vector3d& {
    if (!done[i]) {
      points[i] = Triangulate(rig, left_points[i], right_points[i]);
      done[i] = 1;
    }
    return points[i];
  };
  const Eigen::Matrix3d R = T_left_target.RotationMatrix();
  std::vector<double> errors;
  errors.reserve(neighbours.size());
  for (const auto& [a, b] : neighbours) {
    const Eigen::Vector3d nominal = object_points[b] - object_points[a];
    errors.push_back((point(b) - point(a)).dot(R * nominal.normalized()) - nominal.norm());
  }
  return errors;
}

namespace {

DistanceCheck CheckDistances(const StereoRig& rig, double spacing, const std::vector<StereoPairObservations>& pairs,
                             double max_pair_rms_px) {
  DistanceCheck c;
  for (const auto& p : pairs) {
    // Numbering may differ between the two cameras: take the order that fits the rig.
    std::vector<Eigen::Vector2d> right = p.right_points;
    if (RightNumberingReversed(rig.left, rig.right, rig.T_right_left, p)) std::reverse(right.begin(), right.end());
    Rigid3 T_left_board;  // the one board pose for both views
    const double fit =
        RigidPairRms(rig.left, rig.right, rig.T_right_left, p.object_points, p.left_points, right, &T_left_board);
    if (fit > max_pair_rms_px) {
      char buf[128];
      std::snprintf(buf, sizeof(buf), ": one board pose fits both views with RMS %.2f px > %.2f px (not simultaneous)",
                    fit, max_pair_rms_px);
      c.pairs_skipped.push_back(p.left_file + buf);
      continue;
    }
    const auto neighbours = TargetNeighbourPairs(p.object_points, spacing);
    if (neighbours.empty()) {
      c.pairs_skipped.push_back(p.left_file + ": no two of its points are the target's spacing apart");
      continue;
    }
    ++c.pairs_checked;
    PairDistanceCheck pc;
    pc.left_file = p.left_file;
    pc.right_file = p.right_file;
    pc.rigid_rms_px = fit;
    for (double e : NeighbourDistanceErrors(rig, T_left_board, p.object_points, p.left_points, right, neighbours)) {
      c.errors.push_back(e);
      pc.mean_error += e / neighbours.size();
      pc.mean_abs_error += std::abs(e) / neighbours.size();
      pc.max_abs_error = std::max(pc.max_abs_error, std::abs(e));
    }
    const Rigid3 T_left_target = SolveTargetPose(rig.left, p.object_points, p.left_points);
    const Rigid3 T_right_target = SolveTargetPose(rig.right, p.object_points, right);
    const Eigen::Vector3d baseline = rig.T_right_left.translation();
    pc.cameras_disagree_along_baseline =
        ((rig.T_right_left * T_left_target).translation() - T_right_target.translation()).dot(baseline.normalized());
    pc.predicted_bias = spacing * pc.cameras_disagree_along_baseline / baseline.norm();
    c.pairs.push_back(pc);
  }
  c.distances = static_cast<int>(c.errors.size());
  if (c.errors.empty()) return c;
  for (double e : c.errors) {
    c.mean_error += e / c.distances;
    c.mean_abs_error += std::abs(e) / c.distances;
    c.max_abs_error = std::max(c.max_abs_error, std::abs(e));
  }
  for (double e : c.errors) c.std_error += (e - c.mean_error) * (e - c.mean_error) / std::max(1, c.distances - 1);
  c.std_error = std::sqrt(c.std_error);
  return c;
}

}  // namespace

DistanceCheck CheckNeighbourDistances(const StereoRig& rig, const Pattern& pattern,
                                      const std::vector<StereoPairObservations>& pairs, double max_pair_rms_px) {
  return CheckDistances(rig, pattern.spacing, pairs, max_pair_rms_px);
}

DistanceCheck CheckNeighbourDistances(const StereoRig& rig, const std::vector<StereoPairObservations>& pairs,
                                      double max_pair_rms_px) {
  if (pairs.empty()) return DistanceCheck();
  double spacing = 1e300;
  for (const auto& p : pairs) spacing = std::min(spacing, SmallestPointDistance(p.object_points));
  return CheckDistances(rig, spacing, pairs, max_pair_rms_px);
}

}  // namespace flexvi

namespace flexvi {

StereoRectification Rectify(const StereoRig& rig, double alpha) {
  cv::Mat k1, k2, r, t, r1, r2, p1, p2, q;
  cv::eigen2cv(Eigen::Matrix3d(rig.left.CameraMatrix()), k1);
  cv::eigen2cv(Eigen::Matrix3d(rig.right.CameraMatrix()), k2);
  cv::eigen2cv(Eigen::Matrix3d(rig.T_right_left.RotationMatrix()), r);
  cv::eigen2cv(Eigen::Vector3d(rig.T_right_left.translation()), t);
  cv::Rect roi1, roi2;
  const cv::Size size(rig.left.width(), rig.left.height());
  cv::stereoRectify(k1, rig.left.Distortion(), k2, rig.right.Distortion(), size, r, t, r1, r2, p1, p2, q,
                    cv::CALIB_ZERO_DISPARITY, alpha, size, &roi1, &roi2);
  StereoRectification out;
  cv::cv2eigen(r1, out.R1);
  cv::cv2eigen(r2, out.R2);
  cv::cv2eigen(p1, out.P1);
  cv::cv2eigen(p2, out.P2);
  cv::cv2eigen(q, out.Q);
  out.valid_left = {roi1.x, roi1.y, roi1.width, roi1.height};
  out.valid_right = {roi2.x, roi2.y, roi2.width, roi2.height};
  return out;
}

}  // namespace flexvi
