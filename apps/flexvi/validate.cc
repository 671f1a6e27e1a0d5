// flexvi validate camera: cross-validation of the calibration against a noise-only
// reference (calib/cross_validation.h, docs/validation.md): do the parts of the image set
// disagree by more than corner noise explains?
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "common.h"
#include "range_validator.h"
#include "flexvi/calib/cross_validation.h"
#include "flexvi/calib/stereo_cross_validation.h"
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
  if (colon != std::string::npos) {
    name = text.substr(0, colon), count = text.substr(colon + 1);
    // "capture-order:" would otherwise be taken for "capture-order" with the default
    // count.
    Require(!count.empty(), "--split " + text +
                                ": the number of parts after ':' is missing: give a "
                                "whole number from 2 to 1000 "
                                "(capture-order:3), or leave out the ':'");
  }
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

// --runs N [--min-runs M] onto the options' counts (the library's minimum, or N if fewer).
void SetRunCounts(int runs, int min_runs, int* out_min, int* out_max) {
  Require(min_runs <= runs, "--min-runs " + std::to_string(min_runs) + " is above --runs " + std::to_string(runs) +
                                ": give --min-runs at most --runs");
  *out_max = runs;
  *out_min = min_runs > 0 ? min_runs : std::min(*out_min, runs);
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

// The keys every validation's JSON has beside its measures.
void AddRunKeys(const std::string& verdict, int runs, int failed_runs, double relative_se, const char* split,
                const std::string& model, uint64_t seed, nlohmann::json* j) {
  (*j)["verdict"] = verdict;
  (*j)["runs"] = runs;
  (*j)["failed_runs"] = failed_runs;
  (*j)["noise_only_relative_se"] = relative_se;
  (*j)["split"] = split;
  (*j)["model"] = model;
  (*j)["seed"] = seed;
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
  SetRunCounts(a.runs, a.min_runs, &o.min_runs, &o.max_runs);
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
  o.progress = [](const std::string& stage, size_t done, size_t total) {
    Info(stage + " " + std::to_string(done) + " (at most " + std::to_string(total) + ")");
  };
  const CrossValidationResult r = CrossValidateCamera(views, detections.front().width, detections.front().height, o);
  const char* split_name = o.split == ViewSplit::kInterleaved ? "interleaved" : "capture-order";
  if (r.failed_runs) Info("warning: " + std::to_string(r.failed_runs) + " noise-only runs did not calibrate (left out)");
  if (a.json) {
    nlohmann::json j = PairJson(r.overall);
    AddRunKeys(r.verdict, r.runs, r.failed_runs, r.noise_only_relative_se, split_name, ModelText(o.calibration), a.seed,
               &j);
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

struct ValidateStereoArgs {
  StereoImageArgs images;
  CameraCalibrationChoices choices;
  std::string split = "capture-order";
  int runs = StereoCrossValidationOptions().max_runs;
  int min_runs = 0;
  uint64_t seed = 1;
  double depth = 0;
  bool json = false;
};

void RunStereo(const ValidateStereoArgs& a) {
  CrossValidationOptions split;
  ParseSplit(a.split, &split);
  StereoCrossValidationOptions o;
  o.split = split.split;
  o.parts = split.parts;
  SetRunCounts(a.runs, a.min_runs, &o.min_runs, &o.max_runs);
  o.seed = a.seed;
  o.threads = a.images.detection.request.threads;
  o.transfer_depth = a.depth;
  CameraCalibrationChoices choices = a.choices;
  choices.threads = a.images.detection.request.threads;
  if (choices.opencv_compatible) o.calibration = StereoCalibrationOptions::OpenCVCompatible();
  o.calibration.mono = choices.ToOptions();
  o.Check();
  const Pattern pattern = Pattern::Parse(a.images.detection.pattern);
  const DetectedPairs detected = DetectStereoPairs(a.images, pattern);
  CrossValidationOptions split_check;
  split_check.split = o.split;
  split_check.parts = o.parts;
  split_check.min_views_per_part = o.min_pairs_per_part;
  SplitViews(static_cast<int>(detected.pairs.size()), split_check, true);  // too few pairs: refused before any solve
  Info("validating " + std::to_string(detected.pairs.size()) + " pairs in " + std::to_string(o.parts) + " parts (" +
       std::to_string(detected.not_found.size()) + " images without the target, " +
       std::to_string(detected.unmatched.size()) + " without a partner)");
  o.progress = [](const std::string& stage, size_t done, size_t total) {
    Info(stage + " " + std::to_string(done) + " (at most " + std::to_string(total) + ")");
  };
  const StereoCrossValidationResult r = CrossValidateStereo(detected.pairs, detected.width, detected.height, o);
  if (r.failed_runs) Info("warning: " + std::to_string(r.failed_runs) + " noise-only runs did not calibrate (left out)");
  const char* split_name = o.split == ViewSplit::kInterleaved ? "interleaved" : "capture-order";
  const auto measures = [](const StereoCrossValidationPair& p) {
    nlohmann::json j = {{"left", PairJson(p.left)}, {"right", PairJson(p.right)}, {"rig", PairJson(p.rig)}};
    if (p.part_a >= 0) j["parts"] = {p.part_a + 1, p.part_b + 1};
    for (const char* m : {"left", "right", "rig"}) j[m].erase("parts");
    return j;
  };
  if (a.json) {
    nlohmann::json j = measures(r.overall);
    AddRunKeys(r.verdict, r.runs, r.failed_runs, r.noise_only_relative_se, split_name,
               ModelText(o.calibration.mono), a.seed, &j);
    j["rig_depth"] = r.transfer_depth;
    j["unit"] = pattern.unit;
    j["pairs"] = nlohmann::json::array();
    for (const auto& p : r.pairs) j["pairs"].push_back(measures(p));
    j["parts_detail"] = nlohmann::json::array();
    for (size_t p = 0; p < r.parts.size(); ++p) {
      const auto& part = r.parts[p];
      const auto& first = detected.pairs[part.pairs.front()];
      const auto& last = detected.pairs[part.pairs.back()];
      j["parts_detail"].push_back({{"part", p + 1},
                                   {"pairs", part.pairs.size()},
                                   {"first", first.left_file},
                                   {"last", last.left_file},
                                   {"pairs_used", part.result.pairs_used},
                                   {"rms_px", part.result.rms_px},
                                   {"left_noise_sigma_px", part.left_sigma_px},
                                   {"right_noise_sigma_px", part.right_sigma_px}});
    }
    std::cout << FiniteJsonText(j) << "\n";
    return;
  }
  std::printf("split: %d parts, %s; model: %s; rig compared at %.0f %s from the left camera\n", o.parts, split_name,
              ModelText(o.calibration.mono).c_str(), r.transfer_depth, pattern.unit.c_str());
  for (size_t p = 0; p < r.parts.size(); ++p) {
    const auto& part = r.parts[p];
    std::printf("part %zu: %zu pairs (%s .. %s), %d used, rms %.4f px, simulated noise %.4f / %.4f px a coordinate\n",
                p + 1, part.pairs.size(), BaseName(detected.pairs[part.pairs.front()].left_file).c_str(),
                BaseName(detected.pairs[part.pairs.back()].left_file).c_str(), part.result.pairs_used,
                part.result.rms_px, part.left_sigma_px, part.right_sigma_px);
  }
  const auto line = [](const char* what, const CrossValidationPair& c) {
    std::printf("  %-12s observed %.4f px, noise-only %.4f px (sd %.4f), ratio %.2f +- %.2f, model error %.4f px\n",
                what, c.observed_px, c.noise_only_px, c.noise_only_sd_px, c.ratio, c.ratio_se, c.model_error_px);
  };
  for (const auto& p : r.pairs) {
    std::printf("parts %d-%d:\n", p.part_a + 1, p.part_b + 1);
    line("left camera", p.left);
    line("right camera", p.right);
    line("rig", p.rig);
  }
  std::printf("mean of the pairs (%d noise-only runs, the mean's std error %.1f%%):\n", r.runs,
              100 * r.noise_only_relative_se);
  line("left camera", r.overall.left);
  line("right camera", r.overall.right);
  line("rig", r.overall.rig);
  std::printf("%s\n", r.verdict.c_str());
}

void AddSplitAndRunOptions(CLI::App* cmd, std::string* split, int* runs, int* min_runs, uint64_t* seed) {
  cmd->add_option("--split", *split,
                  "capture-order (contiguous parts in file order), interleaved (view i to part i mod K), a number "
                  "of parts K, or capture-order:K / interleaved:K (default 2 parts)")
      ->capture_default_str();
  cmd->add_option("--runs", *runs, "noise-only runs at most (fewer once the mean's standard error is below 5%)")
      ->check(CLI::Range(2, 100000))
      ->capture_default_str();
  cmd->add_option("--min-runs", *min_runs,
                  "noise-only runs at least (default: 20, or --runs if fewer; --runs N --min-runs N: exactly N)")
      ->check(CLI::Range(2, 100000));
  cmd->add_option("--seed", *seed, "seed of the simulated noise")->check(SeedNumber())->capture_default_str();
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
  AddSplitAndRunOptions(cmd, &args->split, &args->runs, &args->min_runs, &args->seed);
  cmd->add_flag("--opencv-compatible", args->choices.opencv_compatible,
                "no board bow, no corner rejection: cv::calibrateCamera's problem");
  AddCameraModelFlags(cmd, &args->choices);
  cmd->callback([args]() { Run(*args); });

  auto stereo_args = std::make_shared<ValidateStereoArgs>();
  auto* stereo = validate->add_subcommand(
      "stereo", "do parts of the pairs give rigs that disagree by more than corner noise explains? (docs/validation.md)");
  stereo_args->images.Add(stereo);
  stereo->add_flag("--json", stereo_args->json, "print the result as one JSON object on stdout");
  AddSplitAndRunOptions(stereo, &stereo_args->split, &stereo_args->runs, &stereo_args->min_runs, &stereo_args->seed);
  stereo->add_option("--rig-depth", stereo_args->depth,
                     "distance from the left camera (target unit) at which the rigs are compared (default: the "
                     "boards' median distance)")
      ->check(CLI::PositiveNumber);
  stereo->add_flag("--opencv-compatible", stereo_args->choices.opencv_compatible,
                   "no board bow, no corner rejection, no pair gate: cv::stereoCalibrate's problem");
  AddCameraModelFlags(stereo, &stereo_args->choices);
  stereo->callback([stereo_args]() { RunStereo(*stereo_args); });
}

}  // namespace flexvi::app
