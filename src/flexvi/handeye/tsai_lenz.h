// Tsai-Lenz: rotation of AX = XB from modified Rodrigues vectors, linear least squares.
//   R. Y. Tsai and R. K. Lenz, "A new technique for fully autonomous and efficient 3D
//   robotics hand/eye calibration", IEEE Trans. Robotics and Automation 5(3), 345-358, 1989.
// With P = 2 sin(theta / 2) n: skew(P_A + P_B) P'_X = P_B - P_A, P_X = 2 P'_X / sqrt(1 +
// |P'_X|^2). Two guards OpenCV 4.6 lacks: P'_X = tan(theta_X / 2) n degenerates as theta_X
// nears 180 degrees, so the problem is solved for X q^T with q the sign-free estimate of
// R_X (movements.h), near the identity; and P_B of a movement near 180 degrees has a sign
// decided by noise, so it is chosen consistent with P_A under q.
#pragma once

#include <vector>

#include "flexvi/handeye/movements.h"

namespace flexvi {

Rigid3 SolveTsaiLenz(const std::vector<Movement>& movements);

}  // namespace flexvi
