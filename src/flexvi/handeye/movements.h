// Movement pairs for AX = XB, and the translation part shared by the rotation-first solvers.
//
// With G_i = T_base_flange and V_i = T_camera_target, the target is fixed in the base
// frame: G_i X V_i = T_base_target for every i, X = T_flange_camera. For a pair (i, j):
//   A = G_j^-1 G_i (flange motion), B = V_j V_i^-1 (camera motion), A X = X B,
// the literature's A = G2^-1 G1, B = V2 V1^-1 for target poses in the camera frame. (For
// camera poses in the target frame W_i = V_i^-1 this is B = W_j^-1 W_i, the 2014 form.)
// Eye-to-hand (camera fixed, target on the flange) is the same problem with G_i =
// T_flange_base and X = T_base_camera.
#pragma once

#include <vector>

#include "flexvi/geometry/rigid3.h"

namespace flexvi {

enum class PairMode {
  kAll,          // every pair i < j: n (n - 1) / 2 movements (the 2014 method)
  kConsecutive,  // (0, 1), (1, 2), ...
};

struct Movement {
  int i = 0, j = 0;
  Rigid3 A;  // robot (flange) motion
  Rigid3 B;  // camera motion
};

std::vector<Movement> BuildMovements(const std::vector<Rigid3>& G, const std::vector<Rigid3>& V,
                                     PairMode mode);

// Least squares over the movements: (R_A - I) t_X = R_X t_B - t_A.
Eigen::Vector3d SolveHandEyeTranslation(const std::vector<Movement>& movements,
                                        const Eigen::Matrix3d& R_X);

// Kronecker product of two 3x3 matrices (for the vec-form solvers: with column-major vec,
// vec(A X B) = (B^T kron A) vec(X)).
Eigen::Matrix<double, 9, 9> Kron3(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

// Nearest rotation matrix (in the Frobenius sense) to m, by SVD.
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m);

}  // namespace flexvi
