// Target poses tests share (tests only; header only).
#pragma once

#include <cmath>

#include <Eigen/Geometry>

#include "flexvi/geometry/rigid3.h"
#include "flexvi/target/pattern.h"

namespace flexvi::testing {

// The target turned by 180 degrees about its centre, in its own plane: T_target_turned, so
// that T_camera_target * it shows the same board numbered from the other end.
inline Rigid3 TargetTurnedHalfwayRound(const Pattern& pattern) {
  const Eigen::Vector3d centre(0.5 * (pattern.columns - 1) * pattern.spacing,
                               0.5 * (pattern.rows - 1) * pattern.spacing, 0);
  return Rigid3(Eigen::Matrix3d(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ())), centre) *
         Rigid3(Eigen::Matrix3d::Identity(), -centre);
}

}  // namespace flexvi::testing
