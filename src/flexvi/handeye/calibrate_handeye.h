// Hand-eye calibration: closed-form solvers over movement pairs, a nonlinear refinement
// on Ceres, and the diagnostics that say how well the result fits and how well it is known.
//
// Setups: eye-in-hand (camera on the flange; X = T_flange_camera, the target fixed in the
// base frame) and eye-to-hand (camera fixed; X = T_base_camera, the target on the flange).
//
// Every method runs on translations divided by a characteristic length of the data (the
// RMS camera-to-target distance, movements.h) and scales X back: the same poses in mm or
// in m give the same X. Rotations near 180 degrees: the log-based methods take the sign
// of each movement's rotation vector (or quaternion) from a sign-free first estimate.
// Uncertainty (docs/conventions.md, "Hand-eye figures"): `std_dev` is a bootstrap over the
// poses for every method; the refinement's covariance is beside it.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "flexvi/geometry/rigid3.h"
#include "flexvi/handeye/movements.h"
#include "flexvi/handeye/pose_consistency_refine.h"
#include "flexvi/handeye/pose_set.h"

namespace flexvi {

enum class HandEyeMethod {
  kRefined,     // default: Park-Martin, then Ceres on pose consistency
  kParkMartin,
  kTsaiLenz,
  kHoraud,
  kAndreff,
  kDaniilidis,  // dual quaternions (all pairs or consecutive)
  kShah,        // robot-world AX = ZB on absolute poses (no movement pairs)
  kLi,          // robot-world AX = ZB, one linear system
};
enum class HandEyeSetup { kEyeInHand, kEyeToHand };

HandEyeMethod ParseHandEyeMethod(const std::string& name);
std::string HandEyeMethodName(HandEyeMethod method);
bool IsMovementMethod(HandEyeMethod method);  // solves from movement pairs alone

struct HandEyeOptions {
  HandEyeMethod method = HandEyeMethod::kRefined;
  PairMode pairs = PairMode::kAll;
  HandEyeSetup setup = HandEyeSetup::kEyeInHand;
  // Below these the motions leave X undetermined or badly conditioned (see Check in .cc):
  double min_rotation_deg = 5.0;         // largest movement rotation must exceed this
  double min_axis_spread = 0.02;         // second/first eigenvalue of sum (theta n)(theta n)^T
  bool allow_degenerate = false;         // solve anyway, keeping the warning in the result
  HandEyeSolverOptions solver;           // the refinement's tolerances and rounds
  // std_dev: the spread of X over this many resamples of the poses (with replacement);
  // 0 = none (std_dev absent, with that reason).
  int bootstrap_samples = 200;
  uint64_t seed = 1;                     // of the bootstrap's resampling
  // Solve the other setup too and warn when it fits the movements far better.
  bool check_other_setup = true;
  void Check() const;
};

struct MovementResidual {
  int i = 0, j = 0;
  double translation = 0;  // |t(AX) - t(XB)|, pose unit
  double rotation_deg = 0; // angle between R_A R_X and R_X R_B
};

// Standard deviations of X: rotation as a perturbation X = Exp(d) X_hat about the axes of
// X's parent frame (the flange, eye-to-hand the base), degrees; translation per axis of
// that frame, pose unit. `available` false: not computed, `reason` says why.
struct HandEyeStdDev {
  bool available = false;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Zero();
  std::string method;  // how it was computed, when available
  std::string reason;  // why not, when not available
};

struct HandEyeResult {
  Rigid3 X;                       // T_flange_camera (eye-in-hand) or T_base_camera
  std::string x_name;             // "T_flange_camera" or "T_base_camera"
  std::string x_parent;           // "flange" or "base"
  std::string unit;
  std::vector<MovementResidual> movements;
  // Per pose: T_base_target (eye-in-hand) or T_flange_target (eye-to-hand), which must
  // be the same for all poses; its spread is the precision measure.
  std::string fixed_name;         // "T_base_target" or "T_flange_target"
  std::vector<Rigid3> fixed_per_pose;
  Eigen::Vector3d translation_variance = Eigen::Vector3d::Zero();  // per axis, ddof = 1
  double translation_variance_sum = 0;
  double rotation_spread_deg = 0; // RMS angle from the mean rotation
  HandEyeStdDev std_dev;             // the one the tool stands behind (bootstrap over poses)
  HandEyeStdDev std_dev_covariance;  // the refinement's covariance (refined method only)
  // The refinement's solver (refined method only; closed forms have none).
  bool has_solver = false;
  bool converged = true;
  int solver_iterations = 0;
  std::string solver_termination;
  int near_half_turn_movements = 0;  // within kHalfTurnMarginDeg of 180 degrees
  std::vector<std::string> warnings;
  std::vector<std::string> notes;    // how figures were obtained, not problems
};

// Throws flexvi::Error for too few poses or a degenerate motion set (unless allowed).
HandEyeResult CalibrateHandEye(const PoseSet& poses, const HandEyeOptions& options);

// Diagnostics of a given X on a pose set (used by every method and by experiments).
void EvaluateHandEye(const PoseSet& poses, const HandEyeOptions& options, HandEyeResult* result);

// Why these movements leave X undetermined or badly conditioned ("" when they do not).
std::string MotionDegeneracy(const std::vector<Movement>& movements, const HandEyeOptions& options);

// Robot poses as the solvers take them: T_base_flange, or T_flange_base eye-to-hand.
std::vector<Rigid3> RobotPoses(const PoseSet& poses, HandEyeSetup setup);

// X from movements and poses by one method, no checks or diagnostics. Works in units of
// CharacteristicLength(G, V). `refinement`, when given, receives the refinement's details
// (refined method only; covariance in the caller's unit).
Rigid3 SolveHandEye(const std::vector<Rigid3>& G, const std::vector<Rigid3>& V,
                    const std::vector<Movement>& movements, HandEyeMethod method,
                    const HandEyeSolverOptions& solver = {}, PoseConsistencyRefinement* refinement = nullptr);

// Bootstrap std dev of X: `options.bootstrap_samples` resamples of the n poses with
// replacement (indices sorted, so consecutive pairs stay in file order), each solved by
// `solve` (which throws flexvi::Error for a degenerate resample); resamples that cannot
// be solved are left out and counted in `method`.
using HandEyeSolveFn = std::function<Rigid3(const std::vector<size_t>& pose_indices)>;
HandEyeStdDev BootstrapHandEye(size_t num_poses, const Rigid3& X, const HandEyeOptions& options,
                               const HandEyeSolveFn& solve);

// The solve of CalibrateHandEye's method on a subset of the poses (for BootstrapHandEye):
// throws flexvi::Error when the subset's motions are degenerate.
Rigid3 SolveHandEyeSubset(const std::vector<Rigid3>& G, const std::vector<Rigid3>& V,
                          const std::vector<size_t>& pose_indices, const HandEyeOptions& options);

}  // namespace flexvi
