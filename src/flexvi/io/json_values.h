// JSON pieces that every JSON output of flexvi shares (the io writers and the command
// line): matrices as arrays of rows, and intrinsics' standard deviations by name.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "flexvi/calib/mono_calibration.h"

namespace flexvi {

// Rows of numbers: [[m00, m01, ...], [m10, ...], ...].
nlohmann::json MatrixJson(const Eigen::MatrixXd& m);
// Standard deviations as {name: value} for the first `count` intrinsics, the reason
// ("fixed", ...) in place of a value where there is none.
nlohmann::json IntrinsicsStdDevJson(const IntrinsicsStdDev& sd, int count);

}  // namespace flexvi
