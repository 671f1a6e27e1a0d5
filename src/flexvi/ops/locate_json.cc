#include "flexvi/ops/locate_json.h"

#include <nlohmann/json.hpp>

#include "flexvi/io/json_values.h"

namespace flexvi::ops {

nlohmann::json ToJson(const LocateResult& r) {
  const Rigid3& T = r.location.T_camera_target;
  const Eigen::Vector4d q = T.QuaternionXyzw();
  return {
      {"T_camera_target", MatrixJson(T.Matrix())},
      {"translation", {T.translation().x(), T.translation().y(), T.translation().z()}},
      {"quaternion_xyzw", {q[0], q[1], q[2], q[3]}},
      {"unit", r.unit},
      {"rms_px", r.location.rms_px},
      {"homography_target_to_undistorted_px",
       MatrixJson(r.location.homography_target_to_undistorted_px)},
      {"image", r.location.image}};
}

}  // namespace flexvi::ops
