#include "flexvi/io/calibration_json.h"

#include <cmath>

#include "flexvi/io/json_values.h"

namespace flexvi {

namespace {

// The solve's part of CameraCalibrationJson (the board warp's std devs after its value, so
// that they are kept).
nlohmann::json MonoCalibrationJson(const MonoCalibrationResult& r, const Pattern& pattern,
                                   const std::vector<std::pair<std::string, std::string>>& skipped) {
  using nlohmann::json;
  const int n = 4 + NumDistortionCoefficients(r.camera.model());
  json used = json::array();
  for (const auto& v : r.views) {
    json j = {{"file", v.file}, {"rms_px", v.rms_px}, {"points_used", v.points_used},
              {"points_rejected", v.points_rejected}, {"flagged", v.flagged}};
    if (v.flagged) j["flag_reason"] = v.flag_reason;
    used.push_back(j);
  }
  json rejected = json::array();
  for (const auto& [file, reason] : skipped) rejected.push_back({{"file", file}, {"reason", reason}});
  json corners = json::array();
  for (const auto& p : r.rejected_points)
    corners.push_back({{"file", r.views[p.view].file}, {"point", p.point}, {"residual_px", p.residual_px}});
  json out = {{"rms", r.rms_px},
              {"image_width", r.camera.width()},
              {"image_height", r.camera.height()},
              {"camera_matrix", MatrixJson(r.camera.CameraMatrix())},
              {"distortion_model", DistortionModelName(r.camera.model())},
              {"distortion_coefficients", r.camera.Distortion()},
              {"std_dev", IntrinsicsStdDevJson(r.StdDev(), n)},
              {"std_dev_covariance", IntrinsicsStdDevJson(r.StdDevCovariance(), n)},
              {"converged", r.converged},
              {"warnings", r.warnings},
              {"pattern", pattern.ToString()},
              {"unit", pattern.unit},
              {"views_used", used},
              {"views_rejected", rejected},
              {"rejected_corners", corners},
              {"points_used", r.points_used},
              {"solver_iterations", r.iterations}};
  if (r.board_warp_estimated) {
    out["board_warp"] = {{"value", {r.board_warp.x(), r.board_warp.y()}},
                         {"unit", pattern.unit},
                         {"model", "z = w0 (1 - xn^2) + w1 (1 - yn^2), xn, yn in [-1, 1] over the target"}};
  }
  if (!r.std_dev_method.empty()) {
    out["std_dev_method"] = r.std_dev_method;
    if (r.board_warp_estimated) {
      out["board_warp"]["std_dev"] = {r.board_warp_std.x(), r.board_warp_std.y()};
      out["board_warp"]["std_dev_covariance"] = {r.board_warp_std_covariance.x(), r.board_warp_std_covariance.y()};
    }
  }
  if (!r.converged) out["solver_message"] = r.solver_message;
  return out;
}

}  // namespace

nlohmann::json CoverageJson(const ImageCoverage& c) {
  return {{"cells_covered", c.cells_covered},
          {"cells", "fraction of a 10 x 10 grid over the image holding at least one corner"},
          {"corners_x", {c.min_x, c.max_x}},
          {"corners_y", {c.min_y, c.max_y}},
          {"image_corners_covered", {c.corner_covered[0], c.corner_covered[1], c.corner_covered[2], c.corner_covered[3]}},
          {"warnings", c.warnings}};
}

nlohmann::json MetricCrossValidationJson(const MetricCrossValidation& cv) {
  if (cv.folds.empty()) return nullptr;
  nlohmann::json folds = nlohmann::json::array();
  for (const auto& f : cv.folds) {
    nlohmann::json held_out = nlohmann::json::array();
    for (const auto& p : f.pairs)
      held_out.push_back({{"left", p.left_file}, {"right", p.right_file}, {"bias_without", p.bias_without},
                          {"bias_with", p.bias_with}, {"mae_without", p.mae_without}, {"mae_with", p.mae_with}});
    // A fold without held-out distances (failed, or no consistent pair) has no errors.
    const auto stat = [&](double v) { return f.test_distances > 0 ? nlohmann::json(v) : nlohmann::json(); };
    nlohmann::json fold = {{"train_pairs", f.train_pairs}, {"test_pairs_checked", f.test_pairs_checked},
                           {"test_distances", f.test_distances}, {"focal_scale", f.focal_scale},
                           {"bias_without", stat(f.bias_without)}, {"bias_with", stat(f.bias_with)},
                           {"mae_without", stat(f.mae_without)}, {"mae_with", stat(f.mae_with)},
                           {"rms_without", stat(f.rms_without)}, {"rms_with", stat(f.rms_with)},
                           {"pairs", held_out}};
    if (f.test_distances == 0) fold["note"] = "no held-out distance (the fold failed, or no held-out pair is consistent)";
    folds.push_back(fold);
  }
  size_t distances = 0;
  for (const auto& f : cv.folds) distances += f.test_distances;
  const auto pooled = [&](double v) { return distances > 0 ? nlohmann::json(v) : nlohmann::json(); };
  return {{"folds", folds},
          {"folds_helped", cv.folds_helped},
          {"bias_without", pooled(cv.bias_without)},
          {"bias_with", pooled(cv.bias_with)},
          {"mae_without", pooled(cv.mae_without)},
          {"mae_with", pooled(cv.mae_with)},
          {"rms_without", pooled(cv.rms_without)},
          {"rms_with", pooled(cv.rms_with)},
          {"applied", cv.helps},
          {"criterion", "applied when the held-out |bias| is smaller with the step over all folds' neighbour "
                        "distances together and in most folds"}};
}

nlohmann::json StereoStdDevJson(const StereoCalibrationResult& r) {
  using nlohmann::json;
  const int n = 4 + NumDistortionCoefficients(r.left.model());
  auto rig = [](StdDevStatus status, const Eigen::Vector3d& rot, const Eigen::Vector3d& t, double baseline) {
    if (status != StdDevStatus::kEstimated) return json(StdDevStatusName(status));
    return json{{"rotation_vector_deg", {rot.x(), rot.y(), rot.z()}}, {"T", {t.x(), t.y(), t.z()}}, {"baseline", baseline}};
  };
  const Eigen::Vector3d rv = r.T_right_left.AxisAngle() * 180 / M_PI;
  json out = {{"R_rotation_vector_deg", {rv.x(), rv.y(), rv.z()}},
              {"baseline", r.T_right_left.translation().norm()},
              {"converged", r.converged},
              {"warnings", r.warnings}};
  if (!r.converged) out["solver_message"] = r.solver_message;
  if (r.std_dev_method.empty()) return out;
  out["std_dev_method"] = r.std_dev_method;
  out["std_dev"] = {{"M1_D1", IntrinsicsStdDevJson(r.left_std_dev, n)},
                    {"M2_D2", IntrinsicsStdDevJson(r.right_std_dev, n)},
                    {"rig", rig(r.rig_std_dev_status, r.rotation_std_deg, r.translation_std, r.baseline_std)}};
  out["std_dev_covariance"] = {
      {"M1_D1", IntrinsicsStdDevJson(r.left_std_dev_covariance, n)},
      {"M2_D2", IntrinsicsStdDevJson(r.right_std_dev_covariance, n)},
      {"rig", rig(r.rig_std_dev_covariance_status, r.rotation_std_deg_covariance, r.translation_std_covariance,
                  r.baseline_std_covariance)}};
  return out;
}


std::vector<std::string> CameraRunWarnings(const CameraCalibrationRun& run) {
  std::vector<std::string> w = run.result.warnings;
  w.insert(w.end(), run.coverage.warnings.begin(), run.coverage.warnings.end());
  if (run.mixed.looks_mixed && !run.mixed.warning.empty()) w.push_back(run.mixed.warning);
  return w;
}

std::vector<std::string> StereoRunWarnings(const StereoCalibrationRun& run) {
  std::vector<std::string> w = run.result.warnings;
  for (const auto& x : run.left_coverage.warnings) w.push_back("left camera: " + x);
  for (const auto& x : run.right_coverage.warnings) w.push_back("right camera: " + x);
  return w;
}

nlohmann::json CameraCalibrationJson(const CameraCalibrationRun& run) {
  nlohmann::json j = MonoCalibrationJson(run.result, run.pattern, run.skipped);
  j["warnings"] = CameraRunWarnings(run);
  j["coverage"] = CoverageJson(run.coverage);
  const MixedCamerasCheck& mixed = run.mixed;
  j["mixed_cameras"] = {{"checked", mixed.checked}, {"groups", mixed.groups}, {"looks_mixed", mixed.looks_mixed},
                        {"shared_numbers", mixed.shared_numbers}, {"warning", mixed.warning}};
  if (mixed.checked) {
    j["mixed_cameras"]["pooled_rms_px"] = mixed.pooled_rms_px;
    j["mixed_cameras"]["groups_rms_px"] = mixed.groups_rms_px;
  }
  return j;
}

nlohmann::json StereoCalibrationJson(const StereoCalibrationRun& run) {
  const StereoCalibrationResult& r = run.result;
  const StereoDetections& d = run.detections;
  nlohmann::json pairs = nlohmann::json::array();
  for (const auto& p : r.pairs)
    pairs.push_back({{"left", p.left_file}, {"right", p.right_file}, {"used", p.used},
                     {"left_rms_px", p.left_rms_px}, {"right_rms_px", p.right_rms_px},
                     {"epipolar_rms_px", p.epipolar_rms_px}, {"rigid_rms_px", p.rigid_rms_px},
                     {"right_renumbered", p.right_renumbered}, {"reason", p.reason}});
  nlohmann::json not_found = nlohmann::json::array();
  for (const auto& [f, why] : d.not_found) not_found.push_back({{"file", f}, {"reason", why}});
  const Eigen::Vector3d t = r.T_right_left.translation();
  nlohmann::json j = {{"rms", r.rms_px},
                      {"image_width", d.width},
                      {"image_height", d.height},
                      {"M1", MatrixJson(r.left.CameraMatrix())},
                      {"D1", r.left.Distortion()},
                      {"M2", MatrixJson(r.right.CameraMatrix())},
                      {"D2", r.right.Distortion()},
                      {"R", MatrixJson(r.T_right_left.RotationMatrix())},
                      {"T", {t.x(), t.y(), t.z()}},
                      {"E", MatrixJson(r.E)},
                      {"F", MatrixJson(r.F)},
                      {"unit", run.pattern.unit},
                      {"pattern", run.pattern.ToString()},
                      {"board_warp", {r.board_warp.x(), r.board_warp.y()}},
                      {"pairs_used", r.pairs_used},
                      {"corners_rejected", r.corners_rejected},
                      {"focal_scale", r.focal_scale},
                      {"metric_bias_before", r.metric_computed ? nlohmann::json(r.metric_bias_before) : nlohmann::json()},
                      {"metric_bias_after", r.metric_computed ? nlohmann::json(r.metric_bias_after) : nlohmann::json()},
                      {"metric_note", r.metric_note},
                      {"metric_cross_validation", MetricCrossValidationJson(r.metric_cv)},
                      {"pairs", pairs},
                      {"coverage", {{"left", CoverageJson(run.left_coverage)}, {"right", CoverageJson(run.right_coverage)}}},
                      {"unmatched_images", d.unmatched},
                      {"target_not_found", not_found}};
  j.update(StereoStdDevJson(r));
  j["warnings"] = StereoRunWarnings(run);
  return j;
}

}  // namespace flexvi
