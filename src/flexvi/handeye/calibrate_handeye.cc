#include "flexvi/handeye/calibrate_handeye.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Eigenvalues>

#include "flexvi/core/bootstrap.h"
#include "flexvi/core/error.h"
#include "flexvi/handeye/andreff.h"
#include "flexvi/handeye/daniilidis.h"
#include "flexvi/handeye/horaud.h"
#include "flexvi/handeye/park_martin.h"
#include "flexvi/handeye/robot_world.h"
#include "flexvi/handeye/tsai_lenz.h"

namespace flexvi {

namespace {
constexpr double kDeg = M_PI / 180.0;

std::string Format(const char* fmt, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), fmt, a, b, c);
  return buf;
}
}  // namespace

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

bool IsMovementMethod(HandEyeMethod m) {
  return m == HandEyeMethod::kParkMartin || m == HandEyeMethod::kTsaiLenz || m == HandEyeMethod::kHoraud ||
         m == HandEyeMethod::kAndreff || m == HandEyeMethod::kDaniilidis;
}

void HandEyeOptions::Check() const {
  Require(min_rotation_deg >= 0 && min_axis_spread >= 0, "degeneracy thresholds must not be negative");
  Require(bootstrap_samples >= 0, "the number of bootstrap resamples must not be negative");
  solver.Check();
}

std::vector<Rigid3> RobotPoses(const PoseSet& poses, HandEyeSetup setup) {
  if (setup == HandEyeSetup::kEyeInHand) return poses.T_base_flange;
  std::vector<Rigid3> inv;
  for (const auto& g : poses.T_base_flange) inv.push_back(g.Inverse());  // T_flange_base
  return inv;
}

Rigid3 SolveHandEye(const std::vector<Rigid3>& G_in, const std::vector<Rigid3>& V_in,
                    const std::vector<Movement>& movements_in, HandEyeMethod method,
                    const HandEyeSolverOptions& solver, PoseConsistencyRefinement* refinement) {
  // Solve on translations in units of L, then scale back: every method's weighting of
  // translation against rotation equations is then the same in mm as in m.
  const double L = CharacteristicLength(G_in, V_in);
  std::vector<Rigid3> G, V;
  for (const auto& g : G_in) G.push_back(ScaledTranslation(g, 1 / L));
  for (const auto& v : V_in) V.push_back(ScaledTranslation(v, 1 / L));
  std::vector<Movement> movements;
  for (const auto& m : movements_in)
    movements.push_back({m.i, m.j, ScaledTranslation(m.A, 1 / L), ScaledTranslation(m.B, 1 / L)});
  Rigid3 x;
  switch (method) {
    case HandEyeMethod::kParkMartin: x = SolveParkMartin(movements); break;
    case HandEyeMethod::kTsaiLenz: x = SolveTsaiLenz(movements); break;
    case HandEyeMethod::kHoraud: x = SolveHoraud(movements); break;
    case HandEyeMethod::kAndreff: x = SolveAndreff(movements); break;
    case HandEyeMethod::kDaniilidis: x = SolveDaniilidis(movements); break;
    case HandEyeMethod::kRefined: {
      PoseConsistencyRefinement ref = RefinePoseConsistency(G, V, SolveParkMartin(movements), solver, refinement != nullptr);
      x = ref.X;
      if (refinement) {
        ref.X = ScaledTranslation(ref.X, L);
        ref.C = ScaledTranslation(ref.C, L);
        ref.sigma_translation *= L;
        ref.covariance.block<3, 3>(0, 3) *= L;
        ref.covariance.block<3, 3>(3, 0) *= L;
        ref.covariance.block<3, 3>(3, 3) *= L * L;
        *refinement = ref;
      }
      break;
    }
    case HandEyeMethod::kShah:
    case HandEyeMethod::kLi: {
      std::vector<Rigid3> b;
      for (const auto& v : V) b.push_back(v.Inverse());
      x = (method == HandEyeMethod::kShah ? SolveShah(G, b) : SolveLi(G, b)).X;
      break;
    }
  }
  return ScaledTranslation(x, L);
}

std::string MotionDegeneracy(const std::vector<Movement>& movements, const HandEyeOptions& o) {
  // X is determined only by rotations about at least two distinct axes.
  Eigen::Matrix3d spread = Eigen::Matrix3d::Zero();
  double largest = 0;
  for (const auto& mv : movements) {
    const Eigen::Vector3d w = LogSO3(mv.A.RotationMatrix());
    spread += w * w.transpose();
    largest = std::max(largest, w.norm());
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(spread);
  const double ratio = eig.eigenvalues()(1) / std::max(1e-300, eig.eigenvalues()(2));
  if (movements.size() < 2) return "fewer than 2 movements: X is undetermined (give 3 or more poses)";
  if (largest < o.min_rotation_deg * kDeg)
    return Format("the robot rotates by %.2f degrees at most between poses: X's rotation and translation are undetermined (rotate the flange by 10 degrees or more about varied axes)", largest / kDeg);
  if (ratio < o.min_axis_spread)
    return Format("the movements' rotation axes are nearly parallel (spread %.4f): X is badly conditioned (rotate about at least two different axes)", ratio);
  return "";
}

Rigid3 SolveHandEyeSubset(const std::vector<Rigid3>& G, const std::vector<Rigid3>& V,
                          const std::vector<size_t>& idx, const HandEyeOptions& o) {
  std::vector<Rigid3> gb, vb;
  for (size_t i : idx) {
    gb.push_back(G[i]);
    vb.push_back(V[i]);
  }
  const auto movements = BuildMovements(gb, vb, o.pairs);
  const std::string degenerate = MotionDegeneracy(movements, o);
  Require(degenerate.empty(), degenerate);
  return SolveHandEye(gb, vb, movements, o.method, o.solver);
}

HandEyeStdDev BootstrapHandEye(size_t n, const Rigid3& X, const HandEyeOptions& o, const HandEyeSolveFn& solve) {
  HandEyeStdDev out;
  if (o.bootstrap_samples <= 0) {
    out.reason = "not computed: bootstrap resamples set to 0";
    return out;
  }
  // The shared driver (core/bootstrap.h): the same draws as the sorted indices drawn here
  // before (BootstrapTest.CountsAreTheHandEyeDraws), now solved on all cores.
  BootstrapSettings settings;
  settings.samples = o.bootstrap_samples;
  settings.seed = o.seed;
  const BootstrapRun run = RunBootstrap(static_cast<int>(n), settings, [&](size_t, const std::vector<int>& counts,
                                                                          std::vector<double>* f) {
    std::vector<size_t> idx;
    for (size_t i = 0; i < n; ++i)
      for (int c = 0; c < counts[i]; ++c) idx.push_back(i);
    const Rigid3 xb = solve(idx);
    Require(xb.Matrix().allFinite(), "the resample's solution is not finite");  // left out
    Vector6d e;
    e << LogSO3(xb.RotationMatrix() * X.RotationMatrix().transpose()), xb.translation() - X.translation();
    f->assign(e.data(), e.data() + 6);
    return true;
  });
  std::vector<Vector6d> d;
  for (const auto& f : run.figures) d.push_back(Eigen::Map<const Vector6d>(f.data()));
  const int used = static_cast<int>(d.size()), left_out = o.bootstrap_samples - used;
  if (used < std::max(20, o.bootstrap_samples / 2)) {
    out.reason = "not computed: only " + std::to_string(used) + " of " + std::to_string(o.bootstrap_samples) +
                 " resamples of the poses could be solved (the others are degenerate); more poses with varied "
                 "rotations are needed";
    return out;
  }
  Vector6d mean = Vector6d::Zero();
  for (const auto& e : d) mean += e / used;
  Vector6d var = Vector6d::Zero();
  for (const auto& e : d) var += (e - mean).cwiseAbs2() / (used - 1);
  out.available = true;
  out.rotation_deg = var.head<3>().cwiseSqrt() / kDeg;
  out.translation = var.tail<3>().cwiseSqrt();
  out.method = "bootstrap over poses (" + std::to_string(used) + " resamples of the " + std::to_string(n) +
               " poses with replacement, seed " + std::to_string(o.seed) +
               (left_out ? ", " + std::to_string(left_out) + " degenerate resamples left out" : "") + ")";
  return out;
}

void EvaluateHandEye(const PoseSet& poses, const HandEyeOptions& o, HandEyeResult* r) {
  const auto G = RobotPoses(poses, o.setup);
  const auto& V = poses.T_camera_target;
  const bool in_hand = o.setup == HandEyeSetup::kEyeInHand;
  r->x_name = in_hand ? "T_flange_camera" : "T_base_camera";
  r->x_parent = in_hand ? "flange" : "base";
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

namespace {

double RmsRotationMisfitDeg(const std::vector<Movement>& movements, const Rigid3& X) {
  double sq = 0;
  for (const auto& mv : movements) sq += std::pow(RotationAngleBetween(mv.A * X, X * mv.B) / kDeg, 2);
  return std::sqrt(sq / std::max<size_t>(1, movements.size()));
}

// Park-Martin in both setups on the same poses: the rotation misfit of A X = X B is
// unit-free, and for the wrong setup no X makes it small when the rotations vary.
void CheckOtherSetup(const PoseSet& poses, const HandEyeOptions& o, HandEyeResult* r) {
  const HandEyeSetup other = o.setup == HandEyeSetup::kEyeInHand ? HandEyeSetup::kEyeToHand : HandEyeSetup::kEyeInHand;
  const auto& V = poses.T_camera_target;
  double misfit[2];
  int k = 0;
  for (HandEyeSetup s : {o.setup, other}) {
    const auto G = RobotPoses(poses, s);
    const auto mv = BuildMovements(G, V, o.pairs);
    try {
      misfit[k++] = RmsRotationMisfitDeg(mv, SolveHandEye(G, V, mv, HandEyeMethod::kParkMartin));
    } catch (const Error&) {
      return;  // the other setup is degenerate: nothing to compare
    }
  }
  const char* name = other == HandEyeSetup::kEyeInHand ? "eye-in-hand" : "eye-to-hand";
  if (misfit[0] > 3 * misfit[1] && misfit[0] - misfit[1] > 0.05)
    r->warnings.push_back("the poses fit the " + std::string(name) + " setup far better: movement rotation misfit " +
                          Format("%.3g deg against %.3g deg in this setup", misfit[1], misfit[0]) +
                          " (Park-Martin in both); check the setup (eye-in-hand or eye-to-hand), and whether the camera poses are inverted "
                          "(which looks the same to the rotations)");
}

// Where the target is, without its geometry (a pose file's target frame need not have its
// origin on the target; the real set's origin lies behind most cameras): the point nearest
// to every camera's optical axis, in the target frame, which the cameras all look at.
// It must lie in front of every camera (z > 0); poses given the wrong way round, or a
// camera looking away, put it behind some.
void CheckTargetInFront(const PoseSet& poses, HandEyeResult* r) {
  const auto& V = poses.T_camera_target;
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const auto& v : V) {
    const Rigid3 w = v.Inverse();  // T_target_camera
    const Eigen::Vector3d dir = w.RotationMatrix().col(2), c = w.translation();
    const Eigen::Matrix3d p = Eigen::Matrix3d::Identity() - dir * dir.transpose();
    a += p;
    b += p * c;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(a);
  if (!(eig.eigenvalues()(0) > 1e-6 * eig.eigenvalues()(2))) return;  // parallel axes: no such point
  const Eigen::Vector3d look_at = a.ldlt().solve(b);
  std::string list;
  int count = 0;
  for (size_t i = 0; i < V.size(); ++i)
    if (!((V[i] * look_at).z() > 0) && count++ < 10) list += (list.empty() ? "" : ", ") + std::to_string(i);
  if (count == static_cast<int>(V.size()))
    r->warnings.push_back("in every pose the cameras look away from the point their optical axes meet (it has "
                          "z <= 0 in T_camera_target): the camera frame looks along -z (not OpenCV's z-forward "
                          "convention; X is then in that frame), or the camera poses are inverted");
  else if (count > 0)
    r->warnings.push_back("the target lies behind the camera in " + std::to_string(count) + " of " +
                          std::to_string(V.size()) + " poses (" + list + (count > 10 ? ", ..." : "") +
                          "; the point the other cameras' optical axes meet has z <= 0 there): are those camera "
                          "poses wrong (inverted, or in another camera frame)?");
}

}  // namespace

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
  const std::string degenerate = MotionDegeneracy(movements, o);
  if (!degenerate.empty()) {
    if (!o.allow_degenerate) throw Error("degenerate motions: " + degenerate + "; take poses with larger rotations, or allow degenerate motions to solve anyway");
    r.warnings.push_back(degenerate);
  }
  CheckTargetInFront(poses, &r);
  r.near_half_turn_movements = CountNearHalfTurns(movements);
  if (r.near_half_turn_movements > 0)
    r.notes.push_back(std::to_string(r.near_half_turn_movements) +
                      " movements rotate within 10 degrees of 180: the sign of their rotation vectors is taken from a "
                      "sign-free (Kronecker) first estimate of X's rotation");
  PoseConsistencyRefinement ref;
  r.X = SolveHandEye(G, V, movements, o.method, o.solver, &ref);
  Require(r.X.Matrix().allFinite(), "the hand-eye solver failed (no finite solution): check the poses");
  const bool refined = o.method == HandEyeMethod::kRefined;
  if (refined) {
    r.has_solver = true;
    r.converged = ref.converged;
    r.solver_iterations = ref.iterations;
    r.solver_termination = ref.termination;
    if (!ref.converged)
      r.warnings.push_back("the refinement did not converge within " + std::to_string(o.solver.max_iterations) +
                           " iterations per round (" + ref.termination + "); raise the solver's max_iterations");
    if (ref.covariance_ok) {
      r.std_dev_covariance.available = true;
      for (int k = 0; k < 3; ++k) {
        r.std_dev_covariance.rotation_deg[k] = std::sqrt(std::max(0.0, ref.covariance(k, k))) / kDeg;
        r.std_dev_covariance.translation[k] = std::sqrt(std::max(0.0, ref.covariance(3 + k, 3 + k)));
      }
      r.std_dev_covariance.method =
          "refinement covariance: (J^T J)^-1 of the pose-consistency residuals, scaled by their variance " +
          Format("(noise levels %.3g deg, %.3g ", ref.sigma_rotation_deg, ref.sigma_translation) + poses.unit + ")";
    } else {
      r.std_dev_covariance.reason = ref.covariance_note;
    }
  } else {
    r.std_dev_covariance.reason = "not computed: " + HandEyeMethodName(o.method) +
                                  " is a closed form without a covariance; std_dev (bootstrap) is its uncertainty";
  }
  r.std_dev = BootstrapHandEye(G.size(), r.X, o,
                               [&](const std::vector<size_t>& idx) { return SolveHandEyeSubset(G, V, idx, o); });
  if (r.std_dev.available && r.std_dev_covariance.available) {
    double worst = 1;
    std::string which;
    const char* axis = "xyz";
    for (int k = 0; k < 3; ++k)
      for (int part = 0; part < 2; ++part) {
        const double a = part ? r.std_dev.translation[k] : r.std_dev.rotation_deg[k];
        const double b = part ? r.std_dev_covariance.translation[k] : r.std_dev_covariance.rotation_deg[k];
        const double ratio = std::max(a, b) / std::max(1e-300, std::min(a, b));
        if (ratio > worst) {
          worst = ratio;
          which = std::string(part ? "translation " : "rotation ") + axis[k];
        }
      }
    if (worst > 2)
      r.warnings.push_back("the bootstrap and covariance std devs of X disagree by " + Format("%.1fx", worst) + " (" +
                           which + "): the poses' errors are not the independent noise the covariance assumes; "
                           "std_dev states the bootstrap");
  }
  if (o.check_other_setup) CheckOtherSetup(poses, o, &r);
  EvaluateHandEye(poses, o, &r);
  return r;
}

}  // namespace flexvi
