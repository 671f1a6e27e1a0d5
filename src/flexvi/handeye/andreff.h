// Andreff: AX = XB as one linear system in vec(R_X) and t_X (Kronecker products),
// solved by least squares, then R_X projected onto SO(3) and t_X solved again for it.
//   N. Andreff, R. Horaud and B. Espiau, "On-line hand-eye calibration", 3DIM 1999.
#pragma once

#include <vector>

#include "flexvi/handeye/movements.h"

namespace flexvi {

Rigid3 SolveAndreff(const std::vector<Movement>& movements);

}  // namespace flexvi
