// flexvi experiment true-intrinsics: the distribution of every intrinsic parameter over
// many distinct random image subsets, its normal fit with iterated 3-sigma rejection, and
// the fitted means as the camera ("true intrinsics"), beside the calibration on all images.
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "common.h"
#include "flexvi/report/report.h"
#include "flexvi/core/finite_check.h"
#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/output_set.h"
#include "flexvi/experiments/true_intrinsics.h"
#include "flexvi/io/experiment_json.h"
#include "flexvi/pipeline/true_intrinsics_experiment.h"
#include "flexvi/io/camera_yaml.h"
#include "flexvi/report/figures.h"

namespace flexvi::app {

namespace {

struct TrueIntrinsicsArgs {
  DetectionArgs detection;
  std::string out_dir;
  std::string report;
  int runs = 100;
  int size = 12;
  std::string sizes;  // "8,12,20"
  uint64_t seed = 1;
  bool full_model = false;
};

void Run(const TrueIntrinsicsArgs& a) {
  const Pattern pattern = Pattern::Parse(a.detection.pattern);
  TrueIntrinsicsChoices choices;
  choices.runs = a.runs;
  choices.size = a.size;
  if (!a.sizes.empty()) choices.sizes = ParseSubsetSizes(a.sizes);
  choices.seed = a.seed;
  choices.full_model = a.full_model;
  choices.threads = a.detection.request.threads;
  choices.Check();
  OutputSet outputs;  // the folder appears at the end, with every file
  outputs.AddFolder(a.out_dir);
  if (!a.report.empty()) outputs.AddFile(a.report);
  const auto detections = DetectAll(a.detection, pattern);
  const auto views = ViewsFromDetections(pattern, detections);
  Info("calibrating " + std::to_string(a.runs) + " subsets of " + std::to_string(a.size) + " of " +
       std::to_string(views.size()) + " views");
  const TrueIntrinsicsExperiment e =
      RunTrueIntrinsicsExperiment(pattern, views, detections.front().width, detections.front().height, choices,
                                  [](const std::string& stage, size_t d, size_t t) { Progress(stage, d, t); });
  const TrueIntrinsicsResult& r = e.result;
  const MonoCalibrationResult& all = e.all_images;
  for (const auto& f : r.failures) Info("failed " + f);
  const auto& names = TrueIntrinsicsColumnNames();
  const nlohmann::json summary = TrueIntrinsicsSummaryJson(e);
  if (!e.spread.empty()) {
    LineFigure spread{"Spread of the subset calibrations against the subset size", "images per subset",
                      "standard deviation (px)", {}, {{"fx", {}}, {"fy", {}}, {"cx", {}}, {"cy", {}}}, true};
    for (const auto& s : e.spread) {
      spread.x.push_back(s.size);
      for (int c = 1; c <= 4; ++c) spread.series[c - 1].second.push_back(s.std[c]);
    }
    outputs.Write(a.out_dir + "/spread_vs_size.csv", SubsetSizeSpreadCsv(e));
    std::string error;
    if (!WriteLineFigure(&outputs, a.out_dir, "spread_vs_size", spread, &error)) Info("figure skipped: " + error);
  }
  if (!a.report.empty()) outputs.Write(a.report, ReportHtml(summary, ReportOptions()));
  outputs.Write(a.out_dir + "/runs.csv", TrueIntrinsicsRunsCsv(r));
  outputs.Write(a.out_dir + "/summary.json", FiniteJsonText(summary) + "\n");
  outputs.Write(a.out_dir + "/camera.yaml", TrueIntrinsicsCameraYaml(e));
  std::string error;
  std::vector<std::string> stems;
  for (int c = 0; c < kTrueIntrinsicsColumns; ++c) {
    HistogramFigure f;
    f.title = std::string(names[c]) + ": " + std::to_string(r.runs_kept) + " subsets of " + std::to_string(a.size) +
              " images (normal fit after iterated 3-sigma rejection)";
    f.x_label = c == 0 ? "RMS (px)" : (c <= 4 ? std::string(names[c]) + " (px)" : names[c]);
    for (size_t i = 0; i < r.runs.size(); ++i)
      if (r.kept[i]) f.values.push_back(r.runs[i][c]);
    f.mean = r.fits[c].mean;
    f.std = r.fits[c].std;
    stems.push_back(std::string("hist_") + names[c]);
    WriteHistogramFigure(&outputs, a.out_dir, stems.back(), f, &error, false);
  }
  if (!RenderFigures(&outputs, a.out_dir, stems, &error))
    Info("figures skipped: " + error + " (the .gp scripts are in " + a.out_dir + ")");
  outputs.Commit();
  std::printf("model of every run: %s\n", choices.ModelName().c_str());
  std::printf("%-4s %16s %12s %12s   %16s %12s", "", "true (mean)", "subset std", "mean's std", "all images",
              "its std dev");
  if (e.default_all) std::printf("   %16s %12s", "default model", "its std dev");
  std::printf("\n");
  for (int c = 1; c < kTrueIntrinsicsColumns; ++c) {
    std::printf("%-4s %16.6f %12.6f %12.6f   %16.6f %12.6f", names[c], r.fits[c].mean, r.fits[c].std,
                r.fits[c].std_of_mean, all.camera.params()[c - 1], all.std_dev[c - 1]);
    if (e.default_all)
      std::printf("   %16.6f %12.6f", e.default_all->camera.params()[c - 1], e.default_all->std_dev[c - 1]);
    std::printf("\n");
  }
  std::printf("mean's std: the subsets' spread x sqrt(%d / %zu images) (one calibration's precision on all images)\n",
              a.size, views.size());
  if (e.default_all)
    std::printf("the flat model puts fx %+.2f px, cx %+.2f px, cy %+.2f px from the default model (board bow %.3f, "
                "%.3f %s; corner rejection) on all images: the model, not the noise; --full-model runs the default\n",
                r.fits[1].mean - e.default_all->camera.fx(), r.fits[3].mean - e.default_all->camera.cx(),
                r.fits[4].mean - e.default_all->camera.cy(), e.default_all->board_warp.x(),
                e.default_all->board_warp.y(), pattern.unit.c_str());
  std::printf("%d runs kept, %d dropped, %zu failed; written %s (runs.csv, summary.json, camera.yaml, figures)\n",
              r.runs_kept, r.runs_dropped, r.failures.size(), a.out_dir.c_str());
  PrintWarnings(TrueIntrinsicsWarnings(e));
}

}  // namespace

void AddExperimentTrueIntrinsics(CLI::App* experiment) {
  auto args = std::make_shared<TrueIntrinsicsArgs>();
  auto* cmd = experiment->add_subcommand("true-intrinsics", "intrinsics by distribution fitting over random image subsets");
  args->detection.Add(cmd);
  cmd->add_option("--out", args->out_dir, "output folder")->required();
  cmd->add_option("--report", args->report, "also write an HTML report (one self-contained file)");
  cmd->add_option("--runs", args->runs, "number of distinct subsets (m)")->check(CLI::Range(2, 1000000))->capture_default_str();
  cmd->add_option("--size", args->size, "images per subset (n)")->check(CLI::Range(3, 100000))->capture_default_str();
  cmd->add_option("--sizes", args->sizes, "also the spread for these sizes, e.g. 8,12,20");
  cmd->add_option("--seed", args->seed, "random seed")->capture_default_str();
  cmd->add_flag("--full-model", args->full_model, "each subset with the default model of calibrate camera (board bow, corner rejection; slower) "
                "instead of OpenCV's flat model");
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
