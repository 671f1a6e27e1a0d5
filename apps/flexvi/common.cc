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
                                      "required: kind:COLSxROWS:SPACING[unit], e.g. chessboard:9x7:20 (mm by default)");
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
}

DetectorOptions DetectionArgs::Options() const {
  DetectorOptions o;
  o.sector_based = detector == "sector";
  o.cache_dir = no_cache ? "" : (cache_dir.empty() ? DefaultCacheDir() : cache_dir);
  o.threads = threads;
  if (opencv_corners) {
    o.symmetric_refinement = false;
    o.subpix_blur_sigma_px = 0;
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
}

std::vector<std::pair<std::string, std::string>> ListStereoPairs(const StereoImageArgs& a,
                                                                 std::vector<std::string>* unmatched) {
  std::vector<std::pair<std::string, std::string>> files;
  if (!a.pairs_file.empty()) {
    files = ParsePairsList(ReadFile(a.pairs_file), a.pairs_file);
    for (const auto& [l, r] : files)
      Require(FileExists(l) && FileExists(r),
              "pairs list " + Quote(a.pairs_file) + " names a missing file in " + Quote(l + "," + r));
  } else {
    Require(!a.left.empty() && !a.right.empty(), "give --left and --right image sets (or --pairs FILE)");
    files = PairImagesByNumber(ExpandImageSet(a.left), ExpandImageSet(a.right), unmatched);
  }
  Require(!files.empty(), "no image pairs: the left and right file names share no number (give --pairs FILE)");
  return files;
}

DetectedPairs DetectStereoPairs(const StereoImageArgs& a, const Pattern& pattern) {
  DetectedPairs out;
  const std::vector<std::pair<std::string, std::string>> files = ListStereoPairs(a, &out.unmatched);
  std::vector<std::string> left, right;
  for (const auto& [l, r] : files) {
    std::error_code ec;
    Require(!std::filesystem::equivalent(l, r, ec),
            "pair " + Quote(l) + " / " + Quote(r) + " is one file twice: give each camera's own images");
    left.push_back(l);
    right.push_back(r);
  }
  std::vector<std::string> all = left;
  all.insert(all.end(), right.begin(), right.end());
  RequireDistinctImages(all);  // also a left image given as a right one
  const auto progress = [](size_t d, size_t t) { if (t >= 20) Progress("detecting", d, t); };
  const auto dl = DetectImageSet(left, pattern, a.detection.Options(), progress);
  const auto dr = DetectImageSet(right, pattern, a.detection.Options(), progress);
  Require(dl[0].width == dr[0].width && dl[0].height == dr[0].height,
          "left images are " + std::to_string(dl[0].width) + "x" + std::to_string(dl[0].height) +
              " but right images " + std::to_string(dr[0].width) + "x" + std::to_string(dr[0].height) +
              ": both cameras must have one image size");
  out.width = dl[0].width;
  out.height = dl[0].height;
  for (size_t i = 0; i < dl.size(); ++i) {
    if (!dl[i].found) out.not_found.emplace_back(dl[i].file, dl[i].reason);
    if (!dr[i].found) out.not_found.emplace_back(dr[i].file, dr[i].reason);
    if (dl[i].found && dr[i].found) {
      double differ = 0;
      for (size_t k = 0; k < dl[i].points.size(); ++k)
        differ = std::max(differ, (dl[i].points[k] - dr[i].points[k]).cwiseAbs().maxCoeff());
      // The same picture on both sides gives a rig with no baseline.
      Require(differ > 1e-6, "pair " + Quote(dl[i].file) + " / " + Quote(dr[i].file) +
                                 " shows the target at the same pixels in both images (one image twice?): "
                                 "give each camera's own images");
    }
    if (dl[i].found && dr[i].found)
      out.pairs.push_back({dl[i].file, dr[i].file, pattern.Points(), dl[i].points, dr[i].points});
  }
  return out;
}

void RequireCameraFitsImages(const Camera& camera, int width, int height, const std::string& camera_file) {
  Require(camera.width() == width && camera.height() == height,
          "camera file " + Quote(camera_file) + " is for " + std::to_string(camera.width()) + "x" +
              std::to_string(camera.height()) + " images but the images are " + std::to_string(width) + "x" +
              std::to_string(height) + ": give that camera's own calibration");
}

void Info(const std::string& line) { std::fprintf(stderr, "flexvi: %s\n", line.c_str()); }

void Progress(const std::string& what, size_t done, size_t total) {
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  const size_t step = std::max<size_t>(1, total / 10);
  if (done % step == 0 || done == total)
    std::fprintf(stderr, "flexvi: %s %zu/%zu\n", what.c_str(), done, total);
}

std::vector<Detection> DetectAll(const DetectionArgs& args, const Pattern& pattern) {
  const auto files = ExpandImageSet(args.images);
  auto detections = DetectImageSet(files, pattern, args.Options(), [](size_t d, size_t t) {
    if (t >= 20) Progress("detecting", d, t);
  });
  size_t found = 0;
  for (const auto& d : detections) found += d.found;
  Require(found > 0, "the pattern " + pattern.ToString() + " was found in none of the " +
                         std::to_string(files.size()) +
                         " images: check --pattern (inner corners, e.g. 9x7 for a 10x8-square board)");
  return detections;
}

nlohmann::json MatrixJson(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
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
