// Hand-eye calibration: closed-form solvers over movement pairs, a nonlinear refinement
// on Ceres, and the diagnostics that say how well the result fits.
//
// Setups: eye-in-hand (camera on the flange; X = T_flange_camera, the target fixed in the
// base frame) and eye-to-hand (camera fixed; X = T_base_camera, the target on the flange).
#pragma once

#include <string>
#include <vector>

#include "flexvi/geometry/rigid3.h"
#include "flexvi/handeye/movements.h"
#include "flexvi/handeye/pose_set.h"

namespace flexvi {

enum class HandEyeMethod {
  kRefined,     // default: Park-Martin, then Ceres on pose consistency
  kParkMartin,
  kTsaiLenz,
  kHoraud,
  kAndreff,
  kDaniilidis,  // OpenCV's implementation (all pairs only)
  kShah,        // robot-world AX = ZB on absolute poses (no movement pairs)
  kLi,          // robot-world AX = ZB, one linear system
};
enum class HandEyeSetup { kEyeInHand, kEyeToHand };

HandEyeMethod ParseHandEyeMethod(const std::string& name);
std::string HandEyeMethodName(HandEyeMethod method);

struct HandEyeOptions {
  HandEyeMethod method = HandEyeMethod::kRefined;
  PairMode pairs = PairMode::kAll;
  HandEyeSetup setup = HandEyeSetup::kEyeInHand;
  // Below these the motions leave X undetermined or badly conditioned (see Check in .cc):
  double min_rotation_deg = 5.0;         // largest movement rotation must exceed this
  double min_axis_spread = 0.02;         // second/first eigenvalue of sum (theta n)(theta n)^T
  bool allow_degenerate = false;         // solve anyway, keeping the warning in the result
  void Check() const;
};

struct MovementResidual {
  int i = 0, j = 0;
  double translation = 0;  // |t(AX) - t(XB)|, pose unit
  double rotation_deg = 0; // angle between R_A R_X and R_X R_B
};

struct HandEyeResult {
  Rigid3 X;                       // T_flange_camera (eye-in-hand) or T_base_camera
  std::string x_name;             // "T_flange_camera" or "T_base_camera"
  std::string unit;
  std::vector<MovementResidual> movements;
  // Per pose: T_base_target (eye-in-hand) or T_flange_target (eye-to-hand), which must
  // be the same for all poses; its spread is the precision measure.
  std::string fixed_name;         // "T_base_target" or "T_flange_target"
  std::vector<Rigid3> fixed_per_pose;
  Eigen::Vector3d translation_variance = Eigen::Vector3d::Zero();  // per axis, ddof = 1
  double translation_variance_sum = 0;
  double rotation_spread_deg = 0; // RMS angle from the mean rotation
  // Standard deviations of X from the refinement's covariance (translation in the pose
  // unit, rotation vector in degrees); zero for closed-form methods.
  Eigen::Vector3d translation_std = Eigen::Vector3d::Zero();
  Eigen::Vector3d rotation_std_deg = Eigen::Vector3d::Zero();
  std::vector<std::string> warnings;
};

// Throws flexvi::Error for too few poses or a degenerate motion set (unless allowed).
HandEyeResult CalibrateHandEye(const PoseSet& poses, const HandEyeOptions& options);

// Diagnostics of a given X on a pose set (used by every method and by experiments).
void EvaluateHandEye(const PoseSet& poses, const HandEyeOptions& options, HandEyeResult* result);

// Mean of rigid transforms: chordal mean rotation, arithmetic mean translation.
Rigid3 MeanPose(const std::vector<Rigid3>& poses);

// Closed-form or refined X from movements and poses, no checks or diagnostics.
Rigid3 SolveHandEye(const std::vector<Rigid3>& G, const std::vector<Rigid3>& V,
                    const std::vector<Movement>& movements, HandEyeMethod method);

}  // namespace flexvi
