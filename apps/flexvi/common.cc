#include "common.h"

#include <cstdio>
#include <mutex>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"

namespace flexvi::app {

void DetectionArgs::Add(CLI::App* cmd, bool images_required) {
  auto* opt = cmd->add_option("--images", images, "image set: a quoted glob, a folder or a list file (.txt)");
  if (images_required) opt->required();
  cmd->add_option("--pattern", pattern, "kind:COLSxROWS:SPACING[unit], e.g. chessboard:9x7:20 (mm by default)")
      ->capture_default_str();
  cmd->add_option("--detector", detector, "chessboard detector: classic (findChessboardCorners) or sector (SB)")
      ->check(CLI::IsMember({"classic", "sector"}))
      ->capture_default_str();
  cmd->add_option("--cache", cache_dir, "detection cache folder (default ~/.cache/flexvi)");
  cmd->add_flag("--no-cache", no_cache, "detect again, ignore and do not write the cache");
  cmd->add_option("--threads", threads, "worker threads (default: all cores)")->check(CLI::NonNegativeNumber);
}

DetectorOptions DetectionArgs::Options() const {
  DetectorOptions o;
  o.sector_based = detector == "sector";
  o.cache_dir = no_cache ? "" : (cache_dir.empty() ? DefaultCacheDir() : cache_dir);
  o.threads = threads;
  return o;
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

nlohmann::json CalibrationJson(const MonoCalibrationResult& r, const Pattern& pattern,
                               const std::vector<std::pair<std::string, std::string>>& skipped) {
  using nlohmann::json;
  json sd = json::object();
  const int n = 4 + NumDistortionCoefficients(r.camera.model());
  for (int i = 0; i < n; ++i) sd[IntrinsicNames()[i]] = r.std_dev[i];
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
              {"std_dev", sd},
              {"pattern", pattern.ToString()},
              {"unit", pattern.unit},
              {"views_used", used},
              {"views_rejected", rejected},
              {"rejected_corners", corners},
              {"points_used", r.points_used},
              {"solver_iterations", r.iterations}};
  if (r.board_warp_estimated) {
    out["board_warp"] = {{"value", {r.board_warp.x(), r.board_warp.y()}},
                         {"std_dev", {r.board_warp_std.x(), r.board_warp_std.y()}},
                         {"unit", pattern.unit},
                         {"model", "z = w0 (1 - xn^2) + w1 (1 - yn^2), xn, yn in [-1, 1] over the target"}};
  }
  return out;
}

}  // namespace flexvi::app
