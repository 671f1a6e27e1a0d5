// Park-Martin: rotation of AX = XB from the rotation logarithms, in closed form.
//   F. C. Park and B. J. Martin, "Robot sensor calibration: solving AX = XB on the
//   Euclidean group", IEEE Trans. Robotics and Automation 10(5), 717-721, 1994.
// R_X = (M^T M)^(-1/2) M^T with M = sum_k beta_k alpha_k^T, alpha = log R_A, beta = log R_B;
// then the translation by least squares. Each beta's sign is chosen consistent with the
// sign-free rotation estimate (movements.h), which matters for movements near 180 degrees.
#pragma once

#include <vector>

#include "flexvi/handeye/movements.h"

namespace flexvi {

Rigid3 SolveParkMartin(const std::vector<Movement>& movements);

}  // namespace flexvi
