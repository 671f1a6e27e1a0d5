// Horaud-Dornaika: rotation of AX = XB as the unit quaternion minimising
// sum_k |q_A q_X - q_X q_B|^2, the eigenvector of the smallest eigenvalue of a 4x4 matrix.
//   R. Horaud and F. Dornaika, "Hand-eye calibration", Int. J. Robotics Research 14(3),
//   195-210, 1995.
#pragma once

#include <vector>

#include "flexvi/handeye/movements.h"

namespace flexvi {

Rigid3 SolveHoraud(const std::vector<Movement>& movements);

}  // namespace flexvi
