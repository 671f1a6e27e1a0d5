#include "common.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <sstream>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/text.h"

namespace flexvi::app {

void DetectionArgs::Add(CLI::App* cmd, bool images_required) {
  auto* opt = cmd->add_option("--images", images, "image set: a quoted glob, a folder or a list file (.txt)");
  // No default pattern: a default size would calibrate another board at the wrong scale.
  auto* pattern_opt = cmd->add_option("--pattern", pattern,
                                      "required: kind:COLSxROWS:SPACING[unit], e.g. chessboard:9x7:20 (mm by default), charuco:11x8:20:15:DICT_5X5_100, aprilgrid:6x6:25mm:0.3");
  if (images_required) {
    opt->required();
    pattern_opt->required();
  } else {
    opt->needs(pattern_opt);
  }
  cmd->add_option("--detector", detector, "chessboard detector: classic (findChessboardCorners) or sector (SB)")
      ->check(CLI::IsMember({"classic", "sector"}))
      ->capture_default_str();
  cmd->add_option("--cache", cache_dir, "detection cache folder (default ~/.cache/flexvi)");
  cmd->add_flag("--no-cache", no_cache, "detect again, ignore and do not write the cache");
  cmd->add_flag("--opencv-corners", opencv_corners,
                "corners as OpenCV's sample: cornerSubPix on the raw image, no symmetry refinement");
  cmd->add_option("--threads", threads, "worker threads (default: all cores)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--min-corners", min_corners,
                  "boards with ids (charuco, aprilgrid): an image or pair counts with at least this many corners")
      ->check(CLI::Range(4, 100000))
      ->capture_default_str();
}

DetectorOptions DetectionArgs::Options() const {
  DetectorOptions o;
  o.sector_based = detector == "sector";
  o.cache_dir = no_cache ? "" : (cache_dir.empty() ? DefaultCacheDir() : cache_dir);
  o.threads = threads;
  o.min_corners = min_corners;
  if (opencv_corners) {
    o.symmetric_refinement = false;
    o.subpix_blur_sigma_px = 0;
    o.search_full_resolution = true;
  }
  return o;
}

void StereoImageArgs::Add(CLI::App* cmd) {
  cmd->add_option("--left", left, "left camera's images: quoted glob, folder or list file");
  cmd->add_option("--right", right, "right camera's images");
  cmd->add_option("--pairs", pairs_file, "pairs list instead: one 'left,right' line per pair");
  cmd->add_option("--pattern", detection.pattern, "required: kind:COLSxROWS:SPACING[unit], e.g. chessboard:9x7:20")
      ->required();
  cmd->add_option("--detector", detection.detector, "classic | sector")
      ->check(CLI::IsMember({"classic", "sector"}))->capture_default_str();
  cmd->add_option("--cache", detection.cache_dir, "detection cache folder (default ~/.cache/flexvi)");
  cmd->add_flag("--no-cache", detection.no_cache, "detect again");
  cmd->add_flag("--opencv-corners", detection.opencv_corners,
                "corners as OpenCV's sample: cornerSubPix on the raw image, no symmetry refinement");
  cmd->add_option("--threads", detection.threads, "worker threads (default: all cores)");
  cmd->add_option("--min-corners", detection.min_corners,
                  "boards with ids (charuco, aprilgrid): a pair counts with at least this many corners seen in both")
      ->check(CLI::Range(4, 100000))
      ->capture_default_str();
}

std::vector<std::pair<std::string, std::string>> ListStereoPairs(const StereoImageArgs& a,
                                                                 std::vector<std::string>* unmatched) {
  return StereoImagePairs(a.left, a.right, a.pairs_file, unmatched);
}

DetectedPairs DetectStereoPairs(const StereoImageArgs& a, const Pattern& pattern) {
  std::vector<std::string> unmatched;
  const auto files = ListStereoPairs(a, &unmatched);
  DetectedPairs out = flexvi::DetectStereoPairs(files, pattern, a.detection.Options(), DetectionProgress);
  out.unmatched = unmatched;
  return out;
}

void Info(const std::string& line) { std::fprintf(stderr, "flexvi: %s\n", line.c_str()); }

void Progress(const std::string& what, size_t done, size_t total) {
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  const size_t step = std::max<size_t>(1, total / 10);
  if (done % step == 0 || done == total)
    std::fprintf(stderr, "flexvi: %s %zu/%zu\n", what.c_str(), done, total);
}

void DetectionProgress(const std::string& what, size_t done, size_t total) {
  if (total >= 20) Progress(what, done, total);
}

std::vector<Detection> DetectAll(const DetectionArgs& args, const Pattern& pattern) {
  return DetectImages(ExpandImageSet(args.images), pattern, args.Options(), DetectionProgress);
}

nlohmann::json CoverageJson(const ImageCoverage& c) {
  return {{"cells_covered", c.cells_covered},
          {"cells", "fraction of a 10 x 10 grid over the image holding at least one corner"},
          {"corners_x", {c.min_x, c.max_x}},
          {"corners_y", {c.min_y, c.max_y}},
          {"image_corners_covered", {c.corner_covered[0], c.corner_covered[1], c.corner_covered[2], c.corner_covered[3]}},
          {"warnings", c.warnings}};
}

void PrintCoverage(const ImageCoverage& c, const std::string& camera) {
  std::printf("%scorners cover %.0f%% of the image (10 x 10 cells), x %.0f..%.0f px, y %.0f..%.0f px%s\n",
              camera.empty() ? "" : (camera + ": ").c_str(), 100 * c.cells_covered, c.min_x, c.max_x, c.min_y,
              c.max_y, c.warnings.empty() ? "" : " (see the warnings)");
}

nlohmann::json MetricCrossValidationJson(const MetricCrossValidation& cv) {
  if (cv.folds.empty()) return nullptr;
  nlohmann::json folds = nlohmann::json::array();
  for (const auto& f : cv.folds)
    folds.push_back({{"train_pairs", f.train_pairs}, {"test_pairs_checked", f.test_pairs_checked},
                     {"test_distances", f.test_distances}, {"focal_scale", f.focal_scale},
                     {"bias_without", f.bias_without}, {"bias_with", f.bias_with},
                     {"mae_without", f.mae_without}, {"mae_with", f.mae_with},
                     {"rms_without", f.rms_without}, {"rms_with", f.rms_with}});
  return {{"folds", folds},
          {"folds_helped", cv.folds_helped},
          {"bias_without", cv.bias_without},
          {"bias_with", cv.bias_with},
          {"mae_without", cv.mae_without},
          {"mae_with", cv.mae_with},
          {"rms_without", cv.rms_without},
          {"rms_with", cv.rms_with},
          {"applied", cv.helps},
          {"criterion", "applied when the held-out |bias| is smaller with the step over all folds' neighbour "
                        "distances together and in most folds"}};
}

void PrintMetricCrossValidation(const MetricCrossValidation& cv, const std::string& unit) {
  if (cv.folds.empty()) return;
  std::printf("metric depth step %s by %zu-fold cross-validation: held-out neighbour-distance bias %+.4f with, "
              "%+.4f without, MAE %.4f with, %.4f without %s; |bias| smaller with it in %d of %zu folds\n",
              cv.helps ? "kept" : "dropped", cv.folds.size(), cv.bias_with, cv.bias_without, cv.mae_with,
              cv.mae_without, unit.c_str(), cv.folds_helped, cv.folds.size());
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

void AddStdDevOptions(CLI::App* cmd, std::string* method, int* samples, uint64_t* seed) {
  cmd->add_option("--std-dev-method", *method,
                  "how std_dev is computed: bootstrap (over views/pairs, the default: confirmed on held-out "
                  "images) or covariance (independent corner noise; 2-5x too small on real images)")
      ->check(CLI::IsMember({"bootstrap", "covariance"}))
      ->capture_default_str();
  cmd->add_option("--bootstrap-samples", *samples, "bootstrap resamples")->check(CLI::Range(10, 100000))->capture_default_str();
  if (seed) cmd->add_option("--seed", *seed, "bootstrap seed: the same seed gives the same std devs")->capture_default_str();
}

void PrintWarnings(const std::vector<std::string>& warnings) {
  for (const auto& w : warnings) Info("warning: " + w);
}

nlohmann::json CalibrationJson(const MonoCalibrationResult& r, const Pattern& pattern,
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
  if (!r.std_dev_method.empty()) {
    out["std_dev_method"] = r.std_dev_method;
    if (r.board_warp_estimated) {
      out["board_warp"]["std_dev"] = {r.board_warp_std.x(), r.board_warp_std.y()};
      out["board_warp"]["std_dev_covariance"] = {r.board_warp_std_covariance.x(), r.board_warp_std_covariance.y()};
    }
  }
  if (!r.converged) out["solver_message"] = r.solver_message;
  if (r.board_warp_estimated) {
    out["board_warp"] = {{"value", {r.board_warp.x(), r.board_warp.y()}},
                         {"unit", pattern.unit},
                         {"model", "z = w0 (1 - xn^2) + w1 (1 - yn^2), xn, yn in [-1, 1] over the target"}};
  }
  return out;
}

}  // namespace flexvi::app
