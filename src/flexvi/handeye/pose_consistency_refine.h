// Hand-eye refinement on pose consistency: X and the fixed pose C (eye-in-hand:
// C = T_base_target) minimise sum_i |r_i|^2 over the poses, r_i the rotation vector of
// E_i = X^-1 G_i^-1 C V_i^-1 over sigma_rotation and its translation over
// sigma_translation. Both noise levels are re-estimated from the residuals between rounds,
// so the weighting follows the data (and scales with the length unit).
//
// Parameters are tangent perturbations of the current estimate, X = (Exp(d_r) R_X0,
// t_X0 + d_t) (a rotation about the axes of X's parent frame, the flange or the base),
// re-centred each round: no angle-axis singularity at 180 degrees, and the covariance is
// that of the rotation on its manifold, not of angle-axis parameters.
#pragma once

#include <string>
#include <vector>

#include "flexvi/geometry/rigid3.h"

namespace flexvi {

struct HandEyeSolverOptions {
  int max_iterations = 100;           // Ceres iterations per round
  double function_tolerance = 1e-14;  // relative cost change at which a round stops
  double parameter_tolerance = 1e-14; // relative step size at which a round stops
  double gradient_tolerance = 1e-16;  // max-norm of the projected gradient
  int rounds = 3;                     // solves, each with noise levels from the previous one
  void Check() const;
};

struct PoseConsistencyRefinement {
  Rigid3 X, C;
  // Of (d_r in radians, d_t in the pose unit) at the optimum, scaled by the residuals'
  // variance; valid only when covariance_ok (else covariance_note says why).
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  bool covariance_ok = false;
  std::string covariance_note;
  bool converged = true;      // every round met a tolerance within max_iterations
  std::string termination;    // Ceres' message of the last round
  int iterations = 0;         // over all rounds
  double sigma_rotation_deg = 0, sigma_translation = 0;  // RMS residuals at the optimum
};

// G_i = T_base_flange (eye-to-hand: T_flange_base), V_i = T_camera_target, X0 the start.
PoseConsistencyRefinement RefinePoseConsistency(const std::vector<Rigid3>& G, const std::vector<Rigid3>& V,
                                                const Rigid3& X0, const HandEyeSolverOptions& options,
                                                bool with_covariance = true);

// Chordal mean rotation, arithmetic mean translation.
Rigid3 MeanPose(const std::vector<Rigid3>& poses);

}  // namespace flexvi
