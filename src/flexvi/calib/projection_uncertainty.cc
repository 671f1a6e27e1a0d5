#include "flexvi/calib/projection_uncertainty.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "flexvi/calib/board_extent.h"
#include "flexvi/calib/reprojection_cost.h"
#include "flexvi/core/error.h"
#include "flexvi/core/parallel.h"

namespace flexvi {

void ProjectionUncertaintyOptions::Check() const {
  Require(grid_columns >= 2 && grid_columns <= 200, "the uncertainty map must have 2..200 columns");
  for (double d : distances)
    Require(std::isfinite(d) && d > 0, "an uncertainty distance must be a positive number (target unit)");
}

namespace {

double WorstStdDev(const Eigen::Matrix2d& c) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(0.5 * (c + c.transpose()));
  return std::sqrt(std::max(0.0, es.eigenvalues().maxCoeff()));
}

int RowsFor(const Camera& camera, int cols) {
  return std::max(1, static_cast<int>(std::lround(cols * double(camera.height()) / camera.width())));
}

// The point (or, at infinity, the unit direction) along the ray of a cell's centre; false
// when the pixel does not unproject.
bool CellPoint(const Camera& camera, int c, int r, int cols, int rows, double distance, bool at_infinity,
               Eigen::Vector3d* p) {
  const Eigen::Vector2d pixel((c + 0.5) * camera.width() / cols, (r + 0.5) * camera.height() / rows);
  Eigen::Vector2d xy;
  try {
    xy = camera.Unproject(pixel);
  } catch (const Error&) {
    return false;
  }
  const Eigen::Vector3d ray = Eigen::Vector3d(xy.x(), xy.y(), 1.0).normalized();
  *p = at_infinity ? ray : Eigen::Vector3d(distance * ray);
  return true;
}

}  // namespace

MeanBoardMotion MeanMotionThroughBoards(const CalibrationThroughBoards& base,
                                        const CalibrationThroughBoards& perturbed) {
  Require(base.T_camera_board.size() == perturbed.T_camera_board.size(),
          "internal: the perturbed calibration has another number of boards");
  // Sum of w (R_q R_b^T p + t_q - R_q R_b^T t_b): linear in p, so summed once for all
  // points (each map cell took a pass over every board before, 19% of a calibration).
  MeanBoardMotion m{Eigen::Matrix3d::Zero(), Eigen::Vector3d::Zero()};
  double total = 0;
  for (size_t i = 0; i < base.T_camera_board.size(); ++i) {
    const double w = perturbed.weights.empty() ? 1.0 : perturbed.weights[i];
    if (w == 0) continue;
    const Rigid3& b = base.T_camera_board[i];
    const Rigid3& q = perturbed.T_camera_board[i];
    const Eigen::Matrix3d r = q.RotationMatrix() * b.RotationMatrix().transpose();
    m.linear += w * r;
    m.offset += w * (q.translation() - r * b.translation());
    total += w;
  }
  Require(total > 0, "internal: a perturbed calibration without boards");
  m.linear /= total;
  m.offset /= total;
  return m;
}

Eigen::Vector2d ProjectThroughBoards(const Camera& perturbed, const MeanBoardMotion& motion,
                                     const Eigen::Vector3d& p, bool at_infinity) {
  const Eigen::Vector3d carried = at_infinity ? Eigen::Vector3d(motion.linear * p)
                                              : Eigen::Vector3d(motion.linear * p + motion.offset);
  return perturbed.Project(carried);
}

Eigen::Vector2d ProjectThroughBoards(const CalibrationThroughBoards& base, const CalibrationThroughBoards& perturbed,
                                     const Eigen::Vector3d& p, bool at_infinity) {
  return ProjectThroughBoards(perturbed.camera, MeanMotionThroughBoards(base, perturbed), p, at_infinity);
}

namespace {

// A map of `cols` x `rows` cells for points at `distance` (or at infinity), every cell NaN
// until computed.
ProjectionUncertaintyMap UncomputedMap(double distance, bool at_infinity, int cols, int rows) {
  ProjectionUncertaintyMap m;
  m.at_infinity = at_infinity;
  m.distance = distance;
  m.cols = cols;
  m.rows = rows;
  m.std_dev_px.assign(cols * rows, NAN);
  return m;
}

}  // namespace

ProjectionUncertaintyMap EmpiricalProjectionUncertainty(const CalibrationThroughBoards& base,
                                                        const std::vector<CalibrationThroughBoards>& samples,
                                                        double distance, bool at_infinity, int cols, int rows) {
  Require(samples.size() >= 2, "internal: an empirical map needs at least 2 perturbed calibrations");
  ProjectionUncertaintyMap m = UncomputedMap(distance, at_infinity, cols, rows);
  std::vector<MeanBoardMotion> motions;
  for (const auto& s : samples) motions.push_back(MeanMotionThroughBoards(base, s));
  // Rows in parallel: each cell carries its point through every resample.
  ParallelFor(rows, DefaultThreadCount(), [&](size_t row) {
    const int r = static_cast<int>(row);
    for (int c = 0; c < cols; ++c) {
      Eigen::Vector3d p;
      if (!CellPoint(base.camera, c, r, cols, rows, distance, at_infinity, &p)) continue;
      std::vector<Eigen::Vector2d> q;
      Eigen::Vector2d mean = Eigen::Vector2d::Zero();
      for (size_t s = 0; s < samples.size(); ++s) {
        q.push_back(ProjectThroughBoards(samples[s].camera, motions[s], p, at_infinity));
        mean += q.back();
      }
      mean /= static_cast<double>(q.size());
      Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
      for (const auto& x : q) cov += (x - mean) * (x - mean).transpose();
      cov /= static_cast<double>(q.size() - 1);
      if (cov.allFinite()) m.std_dev_px[r * cols + c] = WorstStdDev(cov);
    }
  });
  return m;
}

double MedianBoardDistance(const std::vector<Rigid3>& T, const Eigen::Vector3d& centre) {
  std::vector<double> d;
  for (const auto& t : T) d.push_back((t * centre).norm());
  Require(!d.empty(), "internal: no board poses");
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

namespace {

// The joint information of a camera calibration, in the Schur form the propagation needs:
// shared parameters s (the free intrinsics, then the bow) and one 6-vector pose a view
// (rotation vector, translation: the solver's parameters). H = [[A, B], [B^T, D]].
struct JointInformation {
  std::vector<int> free_idx;
  int ns = 0;
  Eigen::MatrixXd S_inverse;                       // (A - B D^-1 B^T)^-1
  std::vector<Eigen::MatrixXd> B;                  // ns x 6 per view
  std::vector<Eigen::Matrix<double, 6, 6>> D_inverse;
  double sigma2 = 0;
};

// False (with the reason) when the information is singular.
bool BuildJointInformation(const MonoCalibrationResult& r, const std::vector<ViewObservations>& views,
                           const MonoCalibrationOptions& o, JointInformation* ji, std::string* reason) {
  const std::vector<int> constant = ConstantIntrinsicIndices(o);
  for (int i = 0; i < kNumIntrinsics; ++i)
    if (std::find(constant.begin(), constant.end(), i) == constant.end()) ji->free_idx.push_back(i);
  const int nf = static_cast<int>(ji->free_idx.size());
  const int nw = o.estimate_board_warp ? 2 : 0;
  ji->ns = nf + nw;
  BoardExtent extent = BoardExtent::Empty();
  for (const auto& v : views)
    for (const auto& p : v.object_points) extent.Include(p);
  std::vector<std::vector<char>> active(views.size());
  for (size_t v = 0; v < views.size(); ++v) active[v].assign(views[v].object_points.size(), 1);
  for (const auto& p : r.rejected_points) active.at(p.view).at(p.point) = 0;
  std::array<double, kNumIntrinsics> intrinsics = r.camera.params();
  const double aspect = o.fix_aspect_ratio ? o.aspect_ratio : 0.0;
  const std::array<double, 2> warp = {r.board_warp.x(), r.board_warp.y()};
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(ji->ns, ji->ns);
  double sum_sq = 0;
  int residuals = 0;
  for (size_t v = 0; v < views.size(); ++v) {
    std::vector<Eigen::Vector3d> obj;
    std::vector<Eigen::Vector2d> img;
    for (size_t k = 0; k < views[v].object_points.size(); ++k)
      if (active[v][k]) {
        obj.push_back(views[v].object_points[k]);
        img.push_back(views[v].image_points[k]);
      }
    const std::unique_ptr<ceres::CostFunction> cost(
        ViewReprojectionCost::Create(obj, img, o.estimate_board_warp, extent, aspect));
    const int m = cost->num_residuals();
    const Eigen::Vector3d rv = r.views[v].T_camera_target.AxisAngle(), t = r.views[v].T_camera_target.translation();
    const std::array<double, 6> pose = {rv.x(), rv.y(), rv.z(), t.x(), t.y(), t.z()};
    std::vector<double> res(m), jint(m * kNumIntrinsics), jp(m * 6), jw(m * 2);
    const double* params[3] = {intrinsics.data(), pose.data(), warp.data()};
    double* jac[3] = {jint.data(), jp.data(), jw.data()};
    Require(cost->Evaluate(params, res.data(), jac), "internal: the reprojection cost failed");
    Eigen::MatrixXd js(m, ji->ns);
    for (int row = 0; row < m; ++row) {
      for (int c = 0; c < nf; ++c) js(row, c) = jint[row * kNumIntrinsics + ji->free_idx[c]];
      for (int c = 0; c < nw; ++c) js(row, nf + c) = jw[row * 2 + c];
      sum_sq += res[row] * res[row];
    }
    residuals += m;
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>> jpose(jp.data(), m, 6);
    const Eigen::Matrix<double, 6, 6> dd = jpose.transpose() * jpose;
    const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(dd);
    if (ldlt.info() != Eigen::Success || ldlt.vectorD().minCoeff() <= 1e-12 * ldlt.vectorD().maxCoeff()) {
      *reason = "the pose of view " + views[v].file + " is not determined by its corners";
      return false;
    }
    ji->D_inverse.push_back(ldlt.solve(Eigen::Matrix<double, 6, 6>::Identity()));
    ji->B.push_back(js.transpose() * jpose);
    A += js.transpose() * js;
  }
  Eigen::MatrixXd S = A;
  for (size_t v = 0; v < views.size(); ++v) S -= ji->B[v] * ji->D_inverse[v] * ji->B[v].transpose();
  // Singular when the correlation form has an eigenvalue below 1e-12 (as the std devs' test).
  const Eigen::VectorXd scale = S.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd corr = scale.asDiagonal() * S * scale.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(corr);
  if (es.eigenvalues().minCoeff() < 1e-12) {
    *reason = "the views do not determine the model (singular information)";
    return false;
  }
  ji->S_inverse = scale.asDiagonal() *
                  (es.eigenvectors() * es.eigenvalues().cwiseInverse().asDiagonal() * es.eigenvectors().transpose()) *
                  scale.asDiagonal();
  const int num_params = ji->ns + 6 * static_cast<int>(views.size());
  ji->sigma2 = sum_sq / std::max(1, residuals - num_params);
  return true;
}

// The first-order covariance map: Var(q) = sigma^2 G H^-1 G^T with G = dq / d(s, poses),
// through the Schur form: G_p D^-1 G_p^T + u^T S^-1 u, u = G_s^T - sum_i B_i D_i^-1 G_pi^T.
ProjectionUncertaintyMap CovarianceMap(const MonoCalibrationResult& r, const MonoCalibrationOptions& o,
                                       const JointInformation& ji, double distance, bool at_infinity, int cols,
                                       int rows) {
  ProjectionUncertaintyMap m = UncomputedMap(distance, at_infinity, cols, rows);
  const size_t n = r.views.size();
  std::vector<Rigid3> poses;
  std::vector<Eigen::Matrix<double, 6, 1>> pose_params;
  for (const auto& v : r.views) {
    poses.push_back(v.T_camera_target);
    Eigen::Matrix<double, 6, 1> x;
    x << v.T_camera_target.AxisAngle(), v.T_camera_target.translation();
    pose_params.push_back(x);
  }
  const int nf = static_cast<int>(ji.free_idx.size());
  const auto camera_with = [&](const std::array<double, kNumIntrinsics>& p) {
    std::array<double, kNumIntrinsics> q = p;
    if (o.fix_aspect_ratio) q[0] = o.aspect_ratio * q[1];
    return Camera(r.camera.width(), r.camera.height(), r.camera.model(), q);
  };
  for (int row = 0; row < rows; ++row)
    for (int col = 0; col < cols; ++col) {
      Eigen::Vector3d p;
      if (!CellPoint(r.camera, col, row, cols, rows, distance, at_infinity, &p)) continue;
      // Each board's copy of the point (its frame), and their mean back in the camera.
      std::vector<Eigen::Vector3d> in_board(n), back(n);
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (size_t i = 0; i < n; ++i) {
        in_board[i] = at_infinity ? Eigen::Vector3d(poses[i].RotationMatrix().transpose() * p)
                                  : Eigen::Vector3d(poses[i].Inverse() * p);
        back[i] = at_infinity ? Eigen::Vector3d(poses[i].RotationMatrix() * in_board[i])
                              : Eigen::Vector3d(poses[i] * in_board[i]);
        mean += back[i] / static_cast<double>(n);
      }
      // dq / d point (camera frame), and dq / d free intrinsics, by central differences.
      Eigen::Matrix<double, 2, 3> dq_dp;
      const double hp = 1e-6 * std::max(1.0, mean.norm());
      for (int a = 0; a < 3; ++a) {
        const Eigen::Vector3d e = Eigen::Vector3d::Unit(a) * hp;
        dq_dp.col(a) = (r.camera.Project(mean + e) - r.camera.Project(mean - e)) / (2 * hp);
      }
      Eigen::MatrixXd gs = Eigen::MatrixXd::Zero(2, ji.ns);  // the bow's columns stay 0
      for (int c = 0; c < nf; ++c) {
        const int i = ji.free_idx[c];
        const double h = 1e-6 * std::max(1.0, std::abs(r.camera.params()[i]));
        auto plus = r.camera.params(), minus = r.camera.params();
        plus[i] += h;
        minus[i] -= h;
        gs.col(c) = (camera_with(plus).Project(mean) - camera_with(minus).Project(mean)) / (2 * h);
      }
      Eigen::Matrix2d var = Eigen::Matrix2d::Zero();
      Eigen::MatrixXd u = gs.transpose();  // ns x 2
      for (size_t i = 0; i < n; ++i) {
        Eigen::Matrix<double, 3, 6> dp;  // d (board i's copy back in the camera) / d pose_i
        for (int k = 0; k < 6; ++k) {
          const double h = k < 3 ? 1e-7 : 1e-6 * std::max(1.0, pose_params[i].tail<3>().norm());
          Eigen::Matrix<double, 6, 1> xp = pose_params[i], xm = pose_params[i];
          xp[k] += h;
          xm[k] -= h;
          const Rigid3 tp = Rigid3::FromAxisAngle(xp.head<3>(), xp.tail<3>());
          const Rigid3 tm = Rigid3::FromAxisAngle(xm.head<3>(), xm.tail<3>());
          dp.col(k) = at_infinity
                          ? Eigen::Vector3d((tp.RotationMatrix() - tm.RotationMatrix()) * in_board[i] / (2 * h))
                          : Eigen::Vector3d((tp * in_board[i] - tm * in_board[i]) / (2 * h));
        }
        const Eigen::Matrix<double, 2, 6> gp = dq_dp * dp / static_cast<double>(n);
        const Eigen::Matrix<double, 6, 2> y = ji.D_inverse[i] * gp.transpose();
        var += gp * y;
        u -= ji.B[i] * y;
      }
      var += u.transpose() * ji.S_inverse * u;
      var *= ji.sigma2;
      if (var.allFinite()) m.std_dev_px[row * cols + col] = WorstStdDev(var);
    }
  return m;
}

}  // namespace

ProjectionUncertainty CameraProjectionUncertainty(const MonoCalibrationResult& r,
                                                  const std::vector<ViewObservations>& views,
                                                  const MonoCalibrationOptions& o,
                                                  const ProjectionUncertaintyOptions& mo) {
  mo.Check();
  Require(r.views.size() == views.size(), "internal: the views do not match the calibration's");
  ProjectionUncertainty out;
  if (!o.compute_std_dev || r.std_dev_method.empty()) {
    out.reason = "std devs not computed";
    return out;
  }
  BoardExtent extent = BoardExtent::Empty();
  for (const auto& v : views)
    for (const auto& p : v.object_points) extent.Include(p);
  std::vector<Rigid3> poses;
  for (const auto& v : r.views) poses.push_back(v.T_camera_target);
  const double board_distance =
      MedianBoardDistance(poses, Eigen::Vector3d(0.5 * (extent.x_min + extent.x_max), 0.5 * (extent.y_min + extent.y_max), 0));
  struct Wanted {
    std::string label;
    double distance;
    bool infinity;
  };
  std::vector<Wanted> wanted;
  if (mo.at_boards_distance) wanted.push_back({"boards' median distance", board_distance, false});
  for (double d : mo.distances) wanted.push_back({"requested", d, false});
  if (mo.at_infinity) wanted.push_back({"infinity", 0, true});
  const int cols = mo.grid_columns, rows = RowsFor(r.camera, cols);
  const bool bootstrap = o.std_dev_options.method == StdDevMethod::kBootstrap;
  if (bootstrap) {
    if (r.bootstrap_resamples.size() < 10) {
      out.reason = "too few bootstrap resamples solved";
      return out;
    }
    const CalibrationThroughBoards base{r.camera, poses, {}};
    std::vector<CalibrationThroughBoards> samples;
    for (const auto& b : r.bootstrap_resamples) {
      CalibrationThroughBoards s{Camera(r.camera.width(), r.camera.height(), r.camera.model(), b.intrinsics),
                                 b.T_camera_target, {}};
      for (int c : b.view_counts) s.weights.push_back(c);
      samples.push_back(std::move(s));
    }
    for (const auto& w : wanted) {
      out.maps.push_back(EmpiricalProjectionUncertainty(base, samples, w.distance, w.infinity, cols, rows));
      out.maps.back().label = w.label;
    }
    out.method = "bootstrap over views: each of the " + std::to_string(samples.size()) +
                 " resamples' intrinsics and board poses carry the point through the boards (sample covariance)";
  } else {
    JointInformation ji;
    if (!BuildJointInformation(r, views, o, &ji, &out.reason)) return out;
    for (const auto& w : wanted) {
      out.maps.push_back(CovarianceMap(r, o, ji, w.distance, w.infinity, cols, rows));
      out.maps.back().label = w.label;
    }
    out.method = "covariance (independent corner noise): sigma^2 (J^T J)^-1 of the intrinsics, the bow and every "
                 "board pose, propagated through the boards to first order";
  }
  out.computed = true;
  return out;
}

void StereoProjectionUncertainty(const StereoCalibrationResult& r, const std::vector<StereoPairObservations>& pairs,
                                 const ProjectionUncertaintyOptions& mo, ProjectionUncertainty* left,
                                 ProjectionUncertainty* right) {
  mo.Check();
  *left = *right = ProjectionUncertainty();
  std::string reason;
  if (r.std_dev_method.empty())
    reason = "std devs not computed";
  else if (r.std_dev_method.rfind("bootstrap", 0) != 0)
    reason = "for a rig the map is computed from the bootstrap's resamples only (the std dev method here is the "
             "covariance; --std-dev-method bootstrap, the default, gives the map)";
  else if (r.bootstrap_resamples.size() < 10)
    reason = "too few bootstrap resamples solved";
  else if (r.T_left_target.size() != r.pairs.size())
    reason = "the result holds no board poses";
  if (!reason.empty()) {
    left->reason = right->reason = reason;
    return;
  }
  std::vector<size_t> used;
  for (size_t v = 0; v < r.pairs.size(); ++v)
    if (r.pairs[v].used) used.push_back(v);
  BoardExtent extent = BoardExtent::Empty();
  for (const auto& pair : pairs)
    for (const auto& p : pair.object_points) extent.Include(p);
  Require(extent.Spans(), "internal: the pairs' target points span no area");
  const Eigen::Vector3d centre(0.5 * (extent.x_min + extent.x_max), 0.5 * (extent.y_min + extent.y_max), 0);
  for (const bool is_left : {true, false}) {
    const Camera& camera = is_left ? r.left : r.right;
    CalibrationThroughBoards base{camera, {}, {}};
    for (size_t v : used)
      base.T_camera_board.push_back(is_left ? r.T_left_target[v] : r.T_right_left * r.T_left_target[v]);
    std::vector<CalibrationThroughBoards> samples;
    for (const auto& b : r.bootstrap_resamples) {
      CalibrationThroughBoards s{Camera(camera.width(), camera.height(), camera.model(), is_left ? b.left : b.right),
                                 {}, {}};
      for (size_t v : used) {
        s.T_camera_board.push_back(is_left ? b.T_left_target.at(v) : b.T_right_left * b.T_left_target.at(v));
        s.weights.push_back(b.pair_counts.at(v));
      }
      samples.push_back(std::move(s));
    }
    ProjectionUncertainty* out = is_left ? left : right;
    const int cols = mo.grid_columns, rows = RowsFor(camera, cols);
    if (mo.at_boards_distance) {
      out->maps.push_back(EmpiricalProjectionUncertainty(base, samples, MedianBoardDistance(base.T_camera_board, centre),
                                                         false, cols, rows));
      out->maps.back().label = "boards' median distance";
    }
    for (double d : mo.distances) {
      out->maps.push_back(EmpiricalProjectionUncertainty(base, samples, d, false, cols, rows));
      out->maps.back().label = "requested";
    }
    if (mo.at_infinity) {
      out->maps.push_back(EmpiricalProjectionUncertainty(base, samples, 0, true, cols, rows));
      out->maps.back().label = "infinity";
    }
    out->method = "bootstrap over pairs: each of the " + std::to_string(samples.size()) +
                  " resamples' intrinsics, rig and board poses carry the point through the boards (sample "
                  "covariance)";
    if ((is_left ? r.left_std_dev : r.right_std_dev).status[1] == StdDevStatus::kFixed)
      out->method += "; the intrinsics were held fixed, so their own uncertainty is not in the map";
    out->computed = true;
  }
}

}  // namespace flexvi
