#include "flexvi/handeye/calibrate_handeye.h"

#include <cmath>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "flexvi/core/error.h"
#include "flexvi/handeye/andreff.h"
#include "flexvi/handeye/horaud.h"
#include "flexvi/handeye/park_martin.h"
#include "flexvi/handeye/robot_world.h"
#include "flexvi/handeye/tsai_lenz.h"

namespace flexvi {

namespace {
constexpr double kDeg = M_PI / 180.0;
}

HandEyeMethod ParseHandEyeMethod(const std::string& n) {
  if (n == "refined") return HandEyeMethod::kRefined;
  if (n == "park") return HandEyeMethod::kParkMartin;
  if (n == "tsai") return HandEyeMethod::kTsaiLenz;
  if (n == "horaud") return HandEyeMethod::kHoraud;
  if (n == "andreff") return HandEyeMethod::kAndreff;
  if (n == "daniilidis") return HandEyeMethod::kDaniilidis;
  if (n == "shah") return HandEyeMethod::kShah;
  if (n == "li") return HandEyeMethod::kLi;
  throw Error("unknown hand-eye method '" + n +
              "': use refined, park, tsai, horaud, andreff, daniilidis, shah or li");
}

std::string HandEyeMethodName(HandEyeMethod m) {
  switch (m) {
    case HandEyeMethod::kRefined: return "refined";
    case HandEyeMethod::kParkMartin: return "park";
    case HandEyeMethod::kTsaiLenz: return "tsai";
    case HandEyeMethod::kHoraud: return "horaud";
    case HandEyeMethod::kAndreff: return "andreff";
    case HandEyeMethod::kDaniilidis: return "daniilidis";
    case HandEyeMethod::kShah: return "shah";
    case HandEyeMethod::kLi: return "li";
  }
  return "?";
}

void HandEyeOptions::Check() const {
  Require(min_rotation_deg >= 0 && min_axis_spread >= 0, "degeneracy thresholds must not be negative");
  Require(!(method == HandEyeMethod::kDaniilidis && pairs != PairMode::kAll),
          "the daniilidis method (OpenCV's) uses all pairs only: drop --pairs consecutive");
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

// Pose consistency of G_i X V_i = C (C = T_base_target), measured in the camera frame:
// E_i = X^-1 G_i^-1 C V_i^-1 should be the identity. In that frame a camera pose's own
// error enters as it is, and a flange error only through the short lever arm of X; in the
// target frame the camera's rotation error would be amplified by the viewing distance.
// Residual = (rotation vector of E_i / sigma_rotation, its translation / sigma_translation).
struct PoseConsistencyError {
  PoseConsistencyError(const Rigid3& g, const Rigid3& v, double sigma_rotation, double sigma_translation)
      : g_(g), v_(v), w_rot_(1.0 / sigma_rotation), w_trans_(1.0 / sigma_translation) {}

  template <typename T>
  bool operator()(const T* x, const T* c, T* residual) const {
    T rx[9], rc[9];
    ceres::AngleAxisToRotationMatrix(x, ceres::ColumnMajorAdapter3x3(rx));
    ceres::AngleAxisToRotationMatrix(c, ceres::ColumnMajorAdapter3x3(rc));
    const Eigen::Map<const Eigen::Matrix<T, 3, 3>> Rx(rx), Rc(rc);
    const Eigen::Matrix<T, 3, 3> Rg = g_.RotationMatrix().cast<T>(), Rv = v_.RotationMatrix().cast<T>();
    const Eigen::Matrix<T, 3, 1> tx(x[3], x[4], x[5]), tc(c[3], c[4], c[5]);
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

  static ceres::CostFunction* Create(const Rigid3& g, const Rigid3& v, double sr, double st) {
    return new ceres::AutoDiffCostFunction<PoseConsistencyError, 6, 6, 6>(
        new PoseConsistencyError(g, v, sr, st));
  }

  Rigid3 g_, v_;
  double w_rot_, w_trans_;
};

Rigid3 MeanOfFixed(const std::vector<Rigid3>& G, const std::vector<Rigid3>& V, const Rigid3& X) {
  std::vector<Rigid3> fixed;
  for (size_t i = 0; i < G.size(); ++i) fixed.push_back(G[i] * X * V[i]);
  return MeanPose(fixed);
}

struct Refinement {
  Rigid3 X;
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
};

Refinement Refine(const std::vector<Rigid3>& G, const std::vector<Rigid3>& V, const Rigid3& X0) {
  std::array<double, 6> x = ToRotationVectorTranslation(X0), c = ToRotationVectorTranslation(MeanOfFixed(G, V, X0));
  double sigma_r = 0.1 * kDeg, sigma_t = 0.5;  // rad, pose unit; re-estimated below
  Refinement out;
  for (int round = 0; round < 3; ++round) {
    ceres::Problem problem;
    for (size_t i = 0; i < G.size(); ++i)
      problem.AddResidualBlock(PoseConsistencyError::Create(G[i], V[i], sigma_r, sigma_t), nullptr,
                               x.data(), c.data());
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.logging_type = ceres::SILENT;
    so.max_num_iterations = 100;
    so.function_tolerance = 1e-14;
    so.parameter_tolerance = 1e-14;
    so.gradient_tolerance = 1e-16;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    // Re-weight rotation against translation by their residual RMS (noise levels).
    const Rigid3 X = FromRotationVectorTranslation(x), C = FromRotationVectorTranslation(c);
    double sr = 0, st = 0;
    for (size_t i = 0; i < G.size(); ++i) {
      const Rigid3 e = (G[i] * X).Inverse() * C * V[i].Inverse();
      sr += e.AxisAngle().squaredNorm();
      st += e.translation().squaredNorm();
    }
    const double dof = std::max<double>(1, 3.0 * G.size() - 6);
    sr = std::sqrt(sr / dof);
    st = std::sqrt(st / dof);
    out.X = X;
    if (sr < 1e-12 || st < 1e-12) break;  // noise-free: nothing to weigh
    if (round == 2) {
      ceres::Covariance::Options co;
      ceres::Covariance cov(co);
      std::vector<std::pair<const double*, const double*>> blocks = {{x.data(), x.data()}};
      if (cov.Compute(blocks, &problem)) {
        double m[36];
        cov.GetCovarianceBlock(x.data(), x.data(), m);
        const double s2 = 2 * summary.final_cost / std::max<double>(1, 6.0 * G.size() - 12);
        out.covariance = s2 * Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(m);
      }
      break;
    }
    sigma_r = sr;
    sigma_t = st;
  }
  return out;
}

Rigid3 OpenCVDaniilidis(const std::vector<Rigid3>& G, const std::vector<Rigid3>& V) {
  std::vector<cv::Mat> rg, tg, rv, tv;
  for (size_t i = 0; i < G.size(); ++i) {
    cv::Mat m;
    cv::eigen2cv(Eigen::Matrix3d(G[i].RotationMatrix()), m);
    rg.push_back(m.clone());
    cv::eigen2cv(Eigen::Vector3d(G[i].translation()), m);
    tg.push_back(m.clone());
    cv::eigen2cv(Eigen::Matrix3d(V[i].RotationMatrix()), m);
    rv.push_back(m.clone());
    cv::eigen2cv(Eigen::Vector3d(V[i].translation()), m);
    tv.push_back(m.clone());
  }
  cv::Mat r, t;
  cv::calibrateHandEye(rg, tg, rv, tv, r, t, cv::CALIB_HAND_EYE_DANIILIDIS);
  Eigen::Matrix3d re;
  Eigen::Vector3d te;
  cv::cv2eigen(r, re);
  cv::cv2eigen(t, te);
  return Rigid3(re, te);
}

}  // namespace

Rigid3 SolveHandEye(const std::vector<Rigid3>& G, const std::vector<Rigid3>& V,
                    const std::vector<Movement>& movements, HandEyeMethod method) {
  switch (method) {
    case HandEyeMethod::kParkMartin: return SolveParkMartin(movements);
    case HandEyeMethod::kTsaiLenz: return SolveTsaiLenz(movements);
    case HandEyeMethod::kHoraud: return SolveHoraud(movements);
    case HandEyeMethod::kAndreff: return SolveAndreff(movements);
    case HandEyeMethod::kDaniilidis: return OpenCVDaniilidis(G, V);
    case HandEyeMethod::kRefined: return Refine(G, V, SolveParkMartin(movements)).X;
    case HandEyeMethod::kShah:
    case HandEyeMethod::kLi: {
      std::vector<Rigid3> b;
      for (const auto& v : V) b.push_back(v.Inverse());
      return (method == HandEyeMethod::kShah ? SolveShah(G, b) : SolveLi(G, b)).X;
    }
  }
  return Rigid3();
}

namespace {

std::vector<Rigid3> RobotPoses(const PoseSet& poses, HandEyeSetup setup) {
  if (setup == HandEyeSetup::kEyeInHand) return poses.T_base_flange;
  std::vector<Rigid3> inv;
  for (const auto& g : poses.T_base_flange) inv.push_back(g.Inverse());  // T_flange_base
  return inv;
}

}  // namespace

void EvaluateHandEye(const PoseSet& poses, const HandEyeOptions& o, HandEyeResult* r) {
  const auto G = RobotPoses(poses, o.setup);
  const auto& V = poses.T_camera_target;
  const bool in_hand = o.setup == HandEyeSetup::kEyeInHand;
  r->x_name = in_hand ? "T_flange_camera" : "T_base_camera";
  r->fixed_name = in_hand ? "T_base_target" : "T_flange_target";
  r->unit = poses.unit;
  r->movements.clear();
  for (const auto& mv : BuildMovements(G, V, o.pairs)) {
    const Rigid3 ax = mv.A * r->X, xb = r->X * mv.B;
    r->movements.push_back({mv.i, mv.j, TranslationDistance(ax, xb), RotationAngleBetween(ax, xb) / kDeg});
  }
  r->fixed_per_pose.clear();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < G.size(); ++i) {
    r->fixed_per_pose.push_back(G[i] * r->X * V[i]);
    mean += r->fixed_per_pose.back().translation();
  }
  const double n = static_cast<double>(G.size());
  mean /= n;
  r->translation_variance.setZero();
  for (const auto& c : r->fixed_per_pose)
    r->translation_variance += (c.translation() - mean).cwiseAbs2() / (n - 1);
  r->translation_variance_sum = r->translation_variance.sum();
  const Rigid3 mean_pose = MeanPose(r->fixed_per_pose);
  double sq = 0;
  for (const auto& c : r->fixed_per_pose) sq += std::pow(RotationAngleBetween(c, mean_pose) / kDeg, 2);
  r->rotation_spread_deg = std::sqrt(sq / n);
}

HandEyeResult CalibrateHandEye(const PoseSet& poses, const HandEyeOptions& o) {
  o.Check();
  Require(poses.T_base_flange.size() == poses.T_camera_target.size(),
          "robot and camera pose counts differ: they must match one to one");
  Require(poses.T_base_flange.size() >= 3, "hand-eye calibration needs at least 3 poses, got " +
                                               std::to_string(poses.T_base_flange.size()));
  const auto G = RobotPoses(poses, o.setup);
  const auto& V = poses.T_camera_target;
  const auto movements = BuildMovements(G, V, o.pairs);
  HandEyeResult r;
  // Degeneracy: X is determined only by rotations about at least two distinct axes.
  Eigen::Matrix3d spread = Eigen::Matrix3d::Zero();
  double largest = 0;
  for (const auto& mv : movements) {
    const Eigen::Vector3d w = LogSO3(mv.A.RotationMatrix());
    spread += w * w.transpose();
    largest = std::max(largest, w.norm());
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(spread);
  const double ratio = eig.eigenvalues()(1) / std::max(1e-300, eig.eigenvalues()(2));
  if (largest < o.min_rotation_deg * kDeg) {
    char buf[200];
    std::snprintf(buf, sizeof(buf), "the robot rotates by %.2f degrees at most between poses: X's rotation and translation are undetermined (rotate the flange by 10 degrees or more about varied axes)", largest / kDeg);
    r.warnings.push_back(buf);
  } else if (ratio < o.min_axis_spread) {
    char buf[200];
    std::snprintf(buf, sizeof(buf), "the movements' rotation axes are nearly parallel (spread %.4f): X is badly conditioned (rotate about at least two different axes)", ratio);
    r.warnings.push_back(buf);
  }
  if (!r.warnings.empty() && !o.allow_degenerate)
    throw Error("degenerate motions: " + r.warnings.front() + "; --allow-degenerate solves anyway");
  if (o.method == HandEyeMethod::kRefined) {
    const Refinement ref = Refine(G, V, SolveParkMartin(movements));
    r.X = ref.X;
    for (int k = 0; k < 3; ++k) {
      r.rotation_std_deg[k] = std::sqrt(std::max(0.0, ref.covariance(k, k))) / kDeg;
      r.translation_std[k] = std::sqrt(std::max(0.0, ref.covariance(3 + k, 3 + k)));
    }
  } else {
    r.X = SolveHandEye(G, V, movements, o.method);
  }
  Require(r.X.Matrix().allFinite(), "the hand-eye solver failed (no finite solution): check the poses");
  EvaluateHandEye(poses, o, &r);
  return r;
}

}  // namespace flexvi
