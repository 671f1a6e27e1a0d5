// Each corner's residual under a solved camera calibration, computed once (ops/ keeps it in
// every camera result; the report draws it, the JSON lists it).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "flexvi/calib/board_extent.h"
#include "flexvi/calib/mono_calibration.h"

namespace flexvi {

struct CornerResiduals {
  BoardExtent extent = BoardExtent::Empty();  // the target's, over every view's points (the bow's frame)
  // [view][point]: predicted minus observed pixel (px) under the solved camera, board pose
  // and bow, for every point given, rejected ones too.
  std::vector<std::vector<Eigen::Vector2d>> residuals;
};

// The residuals of `views` (those given to CalibrateCamera, in its order) under `r`.
// Throws flexvi::Error when the views are not the calibration's.
CornerResiduals CameraCornerResiduals(const MonoCalibrationResult& r, const std::vector<ViewObservations>& views);

}  // namespace flexvi
