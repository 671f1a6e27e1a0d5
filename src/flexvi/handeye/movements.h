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

#include <cmath>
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

// All pairs of n poses are n (n - 1) / 2 movements, each solved over and kept in memory:
// 1,000 poses (499,500 movements) is the stated limit of PairMode::kAll (time and memory
// in docs/bad-input.md); more poses need PairMode::kConsecutive.
constexpr size_t kMaxAllPairsPoses = 1000;

// Throws flexvi::Error beyond kMaxAllPairsPoses poses with PairMode::kAll.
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

// R_X from the rotation parts alone: R_A R_X = R_X R_B as the null vector of
// (I kron R_A - R_B^T kron I) vec(R_X) (Andreff's rotation rows, smallest right singular
// vector), scaled to det +1 and projected onto SO(3). It takes no logarithm, so a movement
// near 180 degrees, whose rotation vector's sign the log map picks at random, cannot
// mislead it; the log-based solvers use it to choose those signs (ConsistentSign below).
// Throws flexvi::Error when the rotations do not determine R_X.
Eigen::Matrix3d SignFreeRotation(const std::vector<Movement>& movements);

// The other rotation vector of the same rotation: a turn by theta about n is one by
// 2 pi - theta about -n. Near theta = pi both are about pi long and point opposite ways;
// the log map returns one of them, decided by noise.
Eigen::Vector3d OtherRotationVector(const Eigen::Vector3d& w);

// beta (a rotation vector of R_B, or a vector that flips with it, such as Tsai's modified
// Rodrigues vector when other = -beta) made consistent with alpha under the reference
// rotation: A X = X B means beta = R_X^T alpha, so the representation that points along
// R_ref^T alpha is the one that belongs to alpha. Sets *flipped when it changed.
Eigen::Vector3d ConsistentSign(const Eigen::Vector3d& alpha, const Eigen::Vector3d& beta,
                               const Eigen::Vector3d& other, const Eigen::Matrix3d& R_ref,
                               bool* flipped = nullptr);

// Movements whose rotation is within this of 180 degrees: the log map's sign is ambiguous
// there (reported; the solvers resolve it with ConsistentSign).
constexpr double kHalfTurnMarginDeg = 10.0;
int CountNearHalfTurns(const std::vector<Movement>& movements);

// A length that scales with the pose unit: the RMS distance from camera to target (the
// translations of V), or of G when those are all zero. Solvers work on translations
// divided by it, which weights translation equations against rotation ones the same way
// whether the poses are in mm or in m.
double CharacteristicLength(const std::vector<Rigid3>& G, const std::vector<Rigid3>& V);
Rigid3 ScaledTranslation(const Rigid3& t, double factor);

}  // namespace flexvi
