#include "common.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <sstream>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/text.h"
#include "flexvi/report/html.h"
#include "flexvi/ops/calibration_options.h"
#include "option_binding.h"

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
  BindOptions(cmd, &request);
}

void StereoImageArgs::Add(CLI::App* cmd, bool images_required) {
  auto* left_opt = cmd->add_option("--left", left, "left camera's images: quoted glob, folder or list file");
  auto* right_opt = cmd->add_option("--right", right, "right camera's images");
  auto* pairs_opt = cmd->add_option("--pairs", pairs_file, "pairs list instead: one 'left,right' line per pair");
  auto* pattern_opt = cmd->add_option(
      "--pattern", detection.pattern,
      std::string(images_required ? "required" : "with images") + ": kind:COLSxROWS:SPACING[unit], e.g. chessboard:9x7:20");
  // The pattern is needed exactly where images are detected.
  if (images_required) {
    pattern_opt->required();
  } else {
    for (auto* opt : {left_opt, right_opt, pairs_opt}) opt->needs(pattern_opt);
  }
  BindOptions(cmd, &detection.request);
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


void PrintCoverage(const ImageCoverage& c, const std::string& camera) {
  std::printf("%scorners cover %.0f%% of the image (10 x 10 cells), x %.0f..%.0f px, y %.0f..%.0f px%s\n",
              camera.empty() ? "" : (camera + ": ").c_str(), 100 * c.cells_covered, c.min_x, c.max_x, c.min_y,
              c.max_y, c.warnings.empty() ? "" : " (see the warnings)");
}


void PrintMetricCrossValidation(const MetricCrossValidation& cv, const std::string& unit) {
  if (cv.folds.empty()) return;
  std::printf("metric depth step %s by %zu-fold cross-validation: held-out neighbour-distance bias %+.4f with, "
              "%+.4f without, MAE %.4f with, %.4f without %s; |bias| smaller with it in %d of %zu folds\n",
              cv.helps ? "kept" : "dropped", cv.folds.size(), cv.bias_with, cv.bias_without, cv.mae_with,
              cv.mae_without, unit.c_str(), cv.folds_helped, cv.folds.size());
}


void AddCameraModelFlags(CLI::App* cmd, CameraCalibrationChoices* choices) {
  CliBindVisitor v{cmd};
  ops::VisitCameraModelOptions(v, *choices);
}

void AddStdDevOptions(CLI::App* cmd, std::string* method, int* samples, uint64_t* seed) {
  CliBindVisitor v{cmd};
  ops::VisitStdDevOptions(v, *method, *samples, seed);
}

void PrintProjectionUncertainty(const nlohmann::json& u, const std::string& unit, const std::string& camera) {
  const std::string who = camera.empty() ? "" : camera + " ";
  if (!u.at("computed").get<bool>()) {
    std::printf("%sprojection uncertainty: not computed (%s)\n", who.c_str(), u.at("reason").get<std::string>().c_str());
    return;
  }
  for (const auto& m : u.at("maps")) {
    double lo = 1e300, hi = -1;
    for (const auto& row : m.at("std_dev_px"))
      for (const auto& v : row)
        if (v.is_number()) lo = std::min(lo, v.get<double>()), hi = std::max(hi, v.get<double>());
    const std::string where = m.at("at_infinity").get<bool>()
                                  ? std::string("infinity")
                                  : Fmt("%.4g ", m.at("distance").get<double>()) + unit + " (" +
                                        m.at("label").get<std::string>() + ")";
    if (hi < 0)
      std::printf("%sprojection std dev at %s: no cell unprojects\n", who.c_str(), where.c_str());
    else
      std::printf("%sprojection std dev at %s: %.4f .. %.4f px\n", who.c_str(), where.c_str(), lo, hi);
  }
}

void PrintWarnings(const std::vector<std::string>& warnings) {
  for (const auto& w : warnings) Info("warning: " + w);
}


}  // namespace flexvi::app
