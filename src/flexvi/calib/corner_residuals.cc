#include "flexvi/calib/corner_residuals.h"

#include "flexvi/core/error.h"

namespace flexvi {

CornerResiduals CameraCornerResiduals(const MonoCalibrationResult& r, const std::vector<ViewObservations>& views) {
  Require(r.views.size() == views.size(), "internal: the views do not match the calibration's");
  CornerResiduals out;
  for (const auto& v : views)
    for (const auto& p : v.object_points) out.extent.Include(p);
  const bool warp = r.board_warp_estimated && out.extent.Spans();
  out.residuals.resize(views.size());
  for (size_t v = 0; v < views.size(); ++v) {
    Require(r.views[v].file == views[v].file, "internal: the views do not match the calibration's");
    for (size_t k = 0; k < views[v].object_points.size(); ++k) {
      const Eigen::Vector3d p =
          warp ? out.extent.Warped(views[v].object_points[k], r.board_warp) : views[v].object_points[k];
      out.residuals[v].push_back(r.camera.Project(r.views[v].T_camera_target * p) - views[v].image_points[k]);
    }
  }
  return out;
}

}  // namespace flexvi
