#include "flexvi/handeye/pose_consistency_refine.h"

#include <cmath>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <Eigen/SVD>

#include "flexvi/core/error.h"

namespace flexvi {

void HandEyeSolverOptions::Check() const {
  Require(max_iterations >= 1 && rounds >= 1, "the hand-eye solver needs at least one iteration and one round");
  Require(function_tolerance >= 0 && parameter_tolerance >= 0 && gradient_tolerance >= 0,
          "solver tolerances must not be negative");
}

Rigid3 MeanPose(const std::vector<Rigid3>& poses) {
  Eigen::Matrix3d rs = Eigen::Matrix3d::Zero();
  Eigen::Vector3d ts = Eigen::Vector3d::Zero();
  for (const auto& c : poses) {
    rs += c.RotationMatrix();
    ts += c.translation();
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(rs, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  return Rigid3(Eigen::Matrix3d(svd.matrixU() * d * svd.matrixV().transpose()), ts / poses.size());
}

namespace {

// E_i = X^-1 G_i^-1 C V_i^-1 should be the identity. It is measured in the camera frame:
// there a camera pose's own error enters as it is, and a flange error only through the
// short lever arm of X; in the target frame the camera's rotation error would be
// amplified by the viewing distance.
struct PoseConsistencyError {
  PoseConsistencyError(const Rigid3& g, const Rigid3& v, const Rigid3& x0, const Rigid3& c0, double sigma_rotation,
                       double sigma_translation)
      : g_(g), v_(v), x0_(x0), c0_(c0), w_rot_(1.0 / sigma_rotation), w_trans_(1.0 / sigma_translation) {}

  // X = (Exp(dx_r) R_X0, t_X0 + dx_t), C likewise.
  template <typename T>
  bool operator()(const T* dx, const T* dc, T* residual) const {
    T ex[9], ec[9];
    ceres::AngleAxisToRotationMatrix(dx, ceres::ColumnMajorAdapter3x3(ex));
    ceres::AngleAxisToRotationMatrix(dc, ceres::ColumnMajorAdapter3x3(ec));
    const Eigen::Map<const Eigen::Matrix<T, 3, 3>> Ex(ex), Ec(ec);
    const Eigen::Matrix<T, 3, 3> Rx = Ex * x0_.RotationMatrix().cast<T>(), Rc = Ec * c0_.RotationMatrix().cast<T>();
    const Eigen::Matrix<T, 3, 1> tx = x0_.translation().cast<T>() + Eigen::Matrix<T, 3, 1>(dx[3], dx[4], dx[5]);
    const Eigen::Matrix<T, 3, 1> tc = c0_.translation().cast<T>() + Eigen::Matrix<T, 3, 1>(dc[3], dc[4], dc[5]);
    const Eigen::Matrix<T, 3, 3> Rg = g_.RotationMatrix().cast<T>(), Rv = v_.RotationMatrix().cast<T>();
    // Q = G X (T_base_camera); W = C V^-1 (T_base_camera as the target sees it).
    const Eigen::Matrix<T, 3, 3> Rq = Rg * Rx;
    const Eigen::Matrix<T, 3, 1> tq = Rg * tx + g_.translation().cast<T>();
    const Eigen::Matrix<T, 3, 3> Rw = Rc * Rv.transpose();
    const Eigen::Matrix<T, 3, 1> tw = tc - Rw * v_.translation().cast<T>();
    const Eigen::Matrix<T, 3, 3> Re = Rq.transpose() * Rw;
    const Eigen::Matrix<T, 3, 1> te = Rq.transpose() * (tw - tq);
    T aa[3];
    ceres::RotationMatrixToAngleAxis(ceres::ColumnMajorAdapter3x3(Re.data()), aa);
    for (int k = 0; k < 3; ++k) {
      residual[k] = aa[k] * T(w_rot_);
      residual[3 + k] = te[k] * T(w_trans_);
    }
    return true;
  }

  static ceres::CostFunction* Create(const Rigid3& g, const Rigid3& v, const Rigid3& x0, const Rigid3& c0, double sr,
                                     double st) {
    return new ceres::AutoDiffCostFunction<PoseConsistencyError, 6, 6, 6>(
        new PoseConsistencyError(g, v, x0, c0, sr, st));
  }

  Rigid3 g_, v_, x0_, c0_;
  double w_rot_, w_trans_;
};

Rigid3 Perturbed(const Rigid3& t, const std::array<double, 6>& d) {
  return Rigid3(Eigen::Matrix3d(ExpSO3(Eigen::Vector3d(d[0], d[1], d[2])) * t.RotationMatrix()),
                Eigen::Vector3d(t.translation() + Eigen::Vector3d(d[3], d[4], d[5])));
}

// Residuals of every pose in the perturbations dx, dc of X and C.
void AddPoses(const std::vector<Rigid3>& G, const std::vector<Rigid3>& V, const Rigid3& X, const Rigid3& C,
              double sigma_r, double sigma_t, double* dx, double* dc, ceres::Problem* problem) {
  for (size_t i = 0; i < G.size(); ++i)
    problem->AddResidualBlock(PoseConsistencyError::Create(G[i], V[i], X, C, sigma_r, sigma_t), nullptr, dx, dc);
}

// RMS rotation (rad) and translation residual over the degrees of freedom.
std::pair<double, double> ResidualLevels(const std::vector<Rigid3>& G, const std::vector<Rigid3>& V, const Rigid3& X,
                                         const Rigid3& C) {
  double sr = 0, st = 0;
  for (size_t i = 0; i < G.size(); ++i) {
    const Rigid3 e = (G[i] * X).Inverse() * C * V[i].Inverse();
    sr += e.AxisAngle().squaredNorm();
    st += e.translation().squaredNorm();
  }
  const double dof = std::max<double>(1, 3.0 * G.size() - 6);
  return {std::sqrt(sr / dof), std::sqrt(st / dof)};
}

}  // namespace

PoseConsistencyRefinement RefinePoseConsistency(const std::vector<Rigid3>& G, const std::vector<Rigid3>& V,
                                                const Rigid3& X0, const HandEyeSolverOptions& o,
                                                bool with_covariance) {
  o.Check();
  Require(G.size() == V.size() && G.size() >= 3, "the hand-eye refinement needs 3 or more matched poses");
  PoseConsistencyRefinement out;
  out.X = X0;
  std::vector<Rigid3> fixed;
  for (size_t i = 0; i < G.size(); ++i) fixed.push_back(G[i] * X0 * V[i]);
  out.C = MeanPose(fixed);
  // Start from the noise levels the start shows; both scale with the data, so the same
  // poses in mm or in m are weighted alike. Noise-free data: any positive level will do.
  auto [sigma_r, sigma_t] = ResidualLevels(G, V, out.X, out.C);
  const double length = std::max(1e-300, out.C.translation().norm() + X0.translation().norm());
  if (!(sigma_r > 1e-15)) sigma_r = 1e-3;
  if (!(sigma_t > 1e-15 * length)) sigma_t = 1e-3 * length;
  for (int round = 0; round < o.rounds; ++round) {
    std::array<double, 6> dx{}, dc{};
    ceres::Problem problem;
    AddPoses(G, V, out.X, out.C, sigma_r, sigma_t, dx.data(), dc.data(), &problem);
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.logging_type = ceres::SILENT;
    so.max_num_iterations = o.max_iterations;
    so.function_tolerance = o.function_tolerance;
    so.parameter_tolerance = o.parameter_tolerance;
    so.gradient_tolerance = o.gradient_tolerance;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    Require(summary.IsSolutionUsable(), "the hand-eye refinement failed: " + summary.message);
    out.iterations += static_cast<int>(summary.iterations.size());
    out.termination = summary.message;
    if (summary.termination_type == ceres::NO_CONVERGENCE) out.converged = false;
    out.X = Perturbed(out.X, dx);
    out.C = Perturbed(out.C, dc);
    const auto [sr, st] = ResidualLevels(G, V, out.X, out.C);
    out.sigma_rotation_deg = sr * 180.0 / M_PI;
    out.sigma_translation = st;
    const bool last = round == o.rounds - 1 || sr < 1e-12 || st < 1e-12 * length;
    if (last && with_covariance) {
      // Re-linearise at the optimum (perturbations zero) with the noise levels just used.
      std::array<double, 6> zx{}, zc{};
      ceres::Problem at;
      AddPoses(G, V, out.X, out.C, sigma_r, sigma_t, zx.data(), zc.data(), &at);
      ceres::Covariance::Options co;
      co.algorithm_type = ceres::DENSE_SVD;
      ceres::Covariance cov(co);
      std::vector<std::pair<const double*, const double*>> blocks = {{zx.data(), zx.data()}};
      if (cov.Compute(blocks, &at)) {
        double m[36];
        cov.GetCovarianceBlock(zx.data(), zx.data(), m);
        double cost = 0;
        at.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
        const double s2 = 2 * cost / (6.0 * G.size() - 12);
        out.covariance = s2 * Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(m);
        out.covariance_ok = out.covariance.allFinite();
        if (!out.covariance_ok) out.covariance_note = "the covariance is not finite";
      } else {
        out.covariance_note = "rank-deficient Jacobian: the poses do not determine all of X";
      }
    }
    if (last) break;
    sigma_r = sr;
    sigma_t = st;
  }
  return out;
}

}  // namespace flexvi
