#include "flexvi/io/json_values.h"

namespace flexvi {

nlohmann::json MatrixJson(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

nlohmann::json IntrinsicsStdDevJson(const IntrinsicsStdDev& sd, int count) {
  nlohmann::json out = nlohmann::json::object();
  for (int i = 0; i < count; ++i) {
    if (sd.status[i] == StdDevStatus::kEstimated) {
      out[IntrinsicNames()[i]] = sd.value[i];
    } else {
      out[IntrinsicNames()[i]] = StdDevStatusName(sd.status[i]);
    }
  }
  return out;
}

}  // namespace flexvi
