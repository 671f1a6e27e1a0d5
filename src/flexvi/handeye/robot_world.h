// Robot-world / hand-eye calibration, AX = ZB, on absolute poses: A_i = G_i (robot pose),
// B_i = V_i^-1 (camera pose in the target frame), X the hand-eye transform and Z the
// target's pose in the base frame (eye-in-hand: T_base_target), solved together.
//
// Shah: rotations first from the null space of the Kronecker system
//   (I kron R_A) vec(R_X) - (R_B^T kron I) vec(R_Z) = 0,
// then both translations by linear least squares.
//   M. Shah, "Solving the robot-world/hand-eye calibration problem using the Kronecker
//   product", ASME J. Mechanisms and Robotics 5(3), 2013.
// Li: rotations and translations in one linear Kronecker system, then projected onto
// SO(3) and the translations solved again.
//   A. Li, L. Wang and D. Wu, "Simultaneous robot-world and hand-eye calibration using
//   dual-quaternions and Kronecker product", Int. J. Physical Sciences 5(10), 2010.
#pragma once

#include <vector>

#include "flexvi/geometry/rigid3.h"

namespace flexvi {

struct RobotWorldSolution {
  Rigid3 X;
  Rigid3 Z;
};

RobotWorldSolution SolveShah(const std::vector<Rigid3>& A, const std::vector<Rigid3>& B);
RobotWorldSolution SolveLi(const std::vector<Rigid3>& A, const std::vector<Rigid3>& B);

}  // namespace flexvi
