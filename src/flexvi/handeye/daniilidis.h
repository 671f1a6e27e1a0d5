// Daniilidis: AX = XB with dual quaternions, rotation and translation together from the
// two-dimensional null space of a 6K x 8 system, in closed form.
//   K. Daniilidis, "Hand-eye calibration using dual quaternions", Int. J. Robotics
//   Research 18(3), 286-298, 1999.
// The equations hold only for one sign of each movement's dual quaternion (the one whose
// scalar part equals A's); near 180 degrees that scalar part is near 0 and its sign is
// noise, so the sign is chosen with the sign-free rotation estimate (movements.h). OpenCV
// 4.6's implementation has no such guard; on ordinary movements the two agree.
#pragma once

#include <vector>

#include "flexvi/handeye/movements.h"

namespace flexvi {

Rigid3 SolveDaniilidis(const std::vector<Movement>& movements);

}  // namespace flexvi
