// Tsai-Lenz: rotation of AX = XB from modified Rodrigues vectors, linear least squares.
//   R. Y. Tsai and R. K. Lenz, "A new technique for fully autonomous and efficient 3D
//   robotics hand/eye calibration", IEEE Trans. Robotics and Automation 5(3), 345-358, 1989.
// With P = 2 sin(theta / 2) n: skew(P_A + P_B) P'_X = P_B - P_A, P_X = 2 P'_X / sqrt(1 +
// |P'_X|^2). Movements rotating by more than max_angle (default 170 degrees) are left out,
// and when X itself turns by more than 45 degrees the problem is solved again relative to
// the first estimate, since P'_X = tan(theta_X / 2) n degenerates as theta_X nears 180
// degrees (OpenCV 4.6 has neither guard).
#pragma once

#include <vector>

#include "flexvi/handeye/movements.h"

namespace flexvi {

Rigid3 SolveTsaiLenz(const std::vector<Movement>& movements, double max_angle_rad = 170.0 * M_PI / 180.0);

}  // namespace flexvi
