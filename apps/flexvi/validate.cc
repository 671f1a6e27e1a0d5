// flexvi validate camera: cross-validation of the calibration against a noise-only
// reference (calib/cross_validation.h, docs/validation.md): do the parts of the image set
// disagree by more than corner noise explains?
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "common.h"
#include "flexvi/calib/cross_validation.h"
#include "flexvi/core/error.h"
#include "flexvi/core/finite_check.h"

namespace flexvi::app {

namespace {

struct ValidateCameraArgs {
  DetectionArgs detection;
  CameraCalibrationChoices choices;
  std::string split = "capture-order";
  int runs = CrossValidationOptions().max_runs;
  int min_runs = 0;  // 0: the library's minimum, or --runs if fewer
  uint64_t seed = 1;
  bool json = false;
};

// "capture-order", "interleaved", "K", or either name with ":K".
void ParseSplit(const std::string& text, CrossValidationOptions* o) {
  std::string name = text, count;
  const size_t colon = text.find(':');
  if (colon != std::string::npos) name = text.substr(0, colon), count = text.substr(colon + 1);
  if (!name.empty() && name.find_first_not_of("0123456789") == std::string::npos && count.empty()) {
    count = name;
    name = "capture-order";
  }
  Require(name == "capture-order" || name == "interleaved",
          "--split " + text + " is not a split: capture-order, interleaved, a number of parts K, or "
                              "capture-order:K / interleaved:K");
  o->split = name == "interleaved" ? ViewSplit::kInterleaved : ViewSplit::kCaptureOrder;
  if (!count.empty()) {
    Require(count.size() <= 4 && count.find_first_not_of("0123456789") == std::string::npos,
            "--split " + text + ": the number of parts must be a whole number from 2 to 1000");
    o->parts = std::stoi(count);
    Require(o->parts >= 2 && o->parts <= 1000,
            "--split " + text + ": the number of parts must be a whole number from 2 to 1000");
  }
}

std::string BaseName(const std::string& path) { return std::filesystem::path(path).filename().string(); }

nlohmann::json PairJson(const CrossValidationPair& p) {
  nlohmann::json j = {{"observed_px", p.observed_px},         {"noise_only_px", p.noise_only_px},
                      {"noise_only_sd_px", p.noise_only_sd_px}, {"ratio", p.ratio},
                      {"ratio_se", p.ratio_se},               {"model_error_px", p.model_error_px},
                      {"corners_compared", p.pixels}};
  if (p.part_a >= 0) j["parts"] = {p.part_a + 1, p.part_b + 1};
  return j;
}

std::string ModelText(const MonoCalibrationOptions& o) {
  std::string s = DistortionModelName(o.model);
  s += o.estimate_board_warp ? ", board bow" : ", flat board";
  s += o.outlier_sigmas > 0 ? ", corner rejection" : ", no corner rejection";
  return s;
}

void Run(const ValidateCameraArgs& a) {
  CrossValidationOptions o;
  ParseSplit(a.split, &o);
  o.max_runs = a.runs;
  Require(a.min_runs <= a.runs, "--min-runs " + std::to_string(a.min_runs) + " is above --runs " +
                                    std::to_string(a.runs) + ": give --min-runs at most --runs");
  o.min_runs = a.min_runs > 0 ? a.min_runs : std::min(o.min_runs, a.runs);
  o.seed = a.seed;
  o.threads = a.detection.request.threads;
  CameraCalibrationChoices choices = a.choices;
  choices.threads = a.detection.request.threads;
  o.calibration = choices.ToOptions();
  o.Check();
  const Pattern pattern = Pattern::Parse(a.detection.pattern);
  const auto detections = DetectAll(a.detection, pattern);  // once, for every part
  std::vector<std::pair<std::string, std::string>> skipped;
  const auto views = ViewsFromDetections(pattern, detections, &skipped);
  SplitViews(static_cast<int>(views.size()), o);  // too few views: refused before any solve
  Info("validating " + std::to_string(views.size()) + " views in " + std::to_string(o.parts) + " parts (" +
       std::to_string(skipped.size()) + " images without the target)");
  o.progress = [](size_t done, size_t total) {
    Info("noise-only runs " + std::to_string(done) + " (at most " + std::to_string(total) + ")");
  };
  const CrossValidationResult r = CrossValidateCamera(views, detections.front().width, detections.front().height, o);
  const char* split_name = o.split == ViewSplit::kInterleaved ? "interleaved" : "capture-order";
  if (r.failed_runs) Info("warning: " + std::to_string(r.failed_runs) + " noise-only runs did not calibrate (left out)");
  if (a.json) {
    nlohmann::json j = PairJson(r.overall);
    j["verdict"] = r.verdict;
    j["runs"] = r.runs;
    j["failed_runs"] = r.failed_runs;
    j["noise_only_relative_se"] = r.noise_only_relative_se;
    j["split"] = split_name;
    j["model"] = ModelText(o.calibration);
    j["seed"] = a.seed;
    j["pairs"] = nlohmann::json::array();
    for (const auto& p : r.pairs) j["pairs"].push_back(PairJson(p));
    j["parts_detail"] = nlohmann::json::array();
    for (size_t p = 0; p < r.parts.size(); ++p) {
      const auto& part = r.parts[p];
      j["parts_detail"].push_back({{"part", p + 1},
                                   {"views", part.views.size()},
                                   {"first", views[part.views.front()].file},
                                   {"last", views[part.views.back()].file},
                                   {"rms_px", part.rms_px},
                                   {"noise_sigma_px", part.noise_sigma_px},
                                   {"corners_rejected", part.result.rejected_points.size()}});
    }
    std::cout << FiniteJsonText(j) << "\n";
    return;
  }
  std::printf("split: %d parts, %s; model: %s\n", o.parts, split_name, ModelText(o.calibration).c_str());
  for (size_t p = 0; p < r.parts.size(); ++p) {
    const auto& part = r.parts[p];
    std::printf("part %zu: %zu views (%s .. %s), rms %.4f px, simulated noise %.4f px a coordinate\n", p + 1,
                part.views.size(), BaseName(views[part.views.front()].file).c_str(), BaseName(views[part.views.back()].file).c_str(),
                part.rms_px, part.noise_sigma_px);
  }
  for (const auto& p : r.pairs)
    std::printf("parts %d-%d: observed %.4f px, noise-only %.4f px (sd %.4f), ratio %.2f +- %.2f, model error "
                "%.4f px, over %d corners\n",
                p.part_a + 1, p.part_b + 1, p.observed_px, p.noise_only_px, p.noise_only_sd_px, p.ratio, p.ratio_se,
                p.model_error_px, p.pixels);
  std::printf("mean of the pairs: observed %.4f px, noise-only %.4f px, ratio %.2f +- %.2f, model error %.4f px "
              "(%d noise-only runs, the mean's std error %.1f%%)\n",
              r.overall.observed_px, r.overall.noise_only_px, r.overall.ratio, r.overall.ratio_se,
              r.overall.model_error_px, r.runs, 100 * r.noise_only_relative_se);
  std::printf("%s\n", r.verdict.c_str());
}

}  // namespace

void AddValidate(CLI::App* app) {
  auto* validate = app->add_subcommand("validate", "cross-validation against a noise-only reference")
                       ->require_subcommand(1);
  auto args = std::make_shared<ValidateCameraArgs>();
  auto* cmd = validate->add_subcommand(
      "camera", "do parts of the images disagree by more than corner noise explains? (docs/validation.md)");
  args->detection.Add(cmd);
  cmd->add_flag("--json", args->json, "print the result as one JSON object on stdout");
  cmd->add_option("--split", args->split,
                  "capture-order (contiguous parts in file order), interleaved (view i to part i mod K), a number "
                  "of parts K, or capture-order:K / interleaved:K (default 2 parts)")
      ->capture_default_str();
  cmd->add_option("--runs", args->runs,
                  "noise-only runs at most (fewer once the mean's standard error is below 5%)")
      ->check(CLI::Range(2, 100000))->capture_default_str();
  cmd->add_option("--min-runs", args->min_runs, "noise-only runs at least (default: 20, or --runs if fewer; --runs N --min-runs N: exactly N)")
      ->check(CLI::Range(2, 100000));
  cmd->add_option("--seed", args->seed, "seed of the simulated noise")->capture_default_str();
  cmd->add_flag("--opencv-compatible", args->choices.opencv_compatible,
                "no board bow, no corner rejection: cv::calibrateCamera's problem");
  AddCameraModelFlags(cmd, &args->choices);
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
