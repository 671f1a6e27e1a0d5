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

std::string RunsCsv(const TrueIntrinsicsResult& r) {
  std::ostringstream s;
  s.precision(12);
  const auto& names = TrueIntrinsicsColumnNames();
  for (int c = 0; c < kTrueIntrinsicsColumns; ++c) s << (c ? "," : "") << names[c];
  s << ",kept\n";
  for (size_t i = 0; i < r.runs.size(); ++i) {
    for (int c = 0; c < kTrueIntrinsicsColumns; ++c) s << (c ? "," : "") << r.runs[i][c];
    s << "," << static_cast<int>(r.kept[i]) << "\n";
  }
  return s.str();
}

void Run(const TrueIntrinsicsArgs& a) {
  const Pattern pattern = Pattern::Parse(a.detection.pattern);
  std::vector<int> sizes;
  if (!a.sizes.empty()) {
    std::stringstream ss(a.sizes);
    std::string item;
    while (std::getline(ss, item, ',')) {
      try {
        sizes.push_back(std::stoi(item));
      } catch (const std::exception&) {
        throw Error("--sizes '" + a.sizes + "' is not a comma-separated list of numbers (e.g. 8,12,20)");
      }
    }
  }
  OutputSet outputs;  // the folder appears at the end, with every file
  outputs.AddFolder(a.out_dir);
  if (!a.report.empty()) outputs.AddFile(a.report);
  const auto detections = DetectAll(a.detection, pattern);
  std::vector<std::pair<std::string, std::string>> skipped;
  const auto views = ViewsFromDetections(pattern, detections, &skipped);
  const int w = detections.front().width, h = detections.front().height;
  TrueIntrinsicsOptions o;
  o.subset_size = a.size;
  o.num_subsets = a.runs;
  o.seed = a.seed;
  o.threads = a.detection.threads;
  if (a.full_model) o.calibration = MonoCalibrationOptions();
  o.calibration.compute_std_dev = false;  // the runs' spread is the measure here
  // Each run's parameters to about 1e-5 of their spread: looser than a single calibration.
  o.calibration.function_tolerance = 1e-9;
  Info("calibrating " + std::to_string(a.runs) + " subsets of " + std::to_string(a.size) + " of " +
       std::to_string(views.size()) + " views");
  const auto progress = [](size_t d, size_t t) { Progress("subset calibrations", d, t); };
  const TrueIntrinsicsResult r = EstimateTrueIntrinsics(views, w, h, o, progress);
  for (const auto& f : r.failures) Info("failed " + f);
  // The single calibration on all images, with its analytic uncertainty (the covariance:
  // a bootstrap of every view would cost more than the runs), for comparison.
  MonoCalibrationOptions all_options = o.calibration;
  all_options.compute_std_dev = true;
  all_options.std_dev_options.method = StdDevMethod::kCovariance;
  all_options.function_tolerance = MonoCalibrationOptions().function_tolerance;
  const MonoCalibrationResult all = CalibrateCamera(views, w, h, all_options);
  // The model decides the numbers: on boards that bow, the flat model's focal length and
  // principal point sit tens of pixels from the default model's. Say which, and show the
  // default model's calibration on all images beside a flat-model run.
  const std::string model = a.full_model ? "default (board bow + corner rejection, as calibrate camera)"
                                         : "OpenCV (flat board, no corner rejection: the 2014 method)";
  MonoCalibrationResult default_all;
  if (!a.full_model) {
    MonoCalibrationOptions default_options;
    default_options.std_dev_options.method = StdDevMethod::kCovariance;
    default_all = CalibrateCamera(views, w, h, default_options);
  }
  std::vector<double> mean_std_dev;
  for (int c = 1; c < kTrueIntrinsicsColumns; ++c) mean_std_dev.push_back(r.fits[c].std_of_mean);
  const std::string& std_dev_method = r.std_of_mean_method;

  using nlohmann::json;
  const auto& names = TrueIntrinsicsColumnNames();
  json params = json::object(), all_json = json::object();
  for (int c = 0; c < kTrueIntrinsicsColumns; ++c) {
    params[names[c]] = {{"mean", r.fits[c].mean}, {"std", r.fits[c].std}, {"runs_kept", r.runs_kept},
                        {"runs_dropped", r.runs_dropped}, {"times_outside_band", r.fits[c].outside}};
    if (c == 0) continue;
    all_json[names[c]] = {{"value", all.camera.params()[c - 1]}, {"std_dev", all.std_dev[c - 1]}};
    params[names[c]]["std_dev_of_mean"] = mean_std_dev[c - 1];
  }
  all_json["rms"] = all.rms_px;
  json summary = {{"subset_size", a.size},
                  {"runs", r.runs.size()},
                  {"seed", a.seed},
                  {"model", model},
                  {"std_dev_of_mean_method", std_dev_method},
                  {"views", views.size()},
                  {"runs_kept", r.runs_kept},
                  {"runs_dropped", r.runs_dropped},
                  {"runs_failed", r.failures.size()},
                  {"rejection_rounds", r.rounds},
                  {"parameters", params},
                  {"all_images", all_json},
                  {"all_images_std_dev_method", "covariance at the optimum (sigma^2 (J^T J)^-1)"}};
  if (!a.full_model) {
    json d = json::object();
    for (int c = 1; c < kTrueIntrinsicsColumns; ++c)
      d[names[c]] = {{"value", default_all.camera.params()[c - 1]}, {"std_dev", default_all.std_dev[c - 1]}};
    d["rms"] = default_all.rms_px;
    d["board_warp"] = {default_all.board_warp.x(), default_all.board_warp.y()};
    summary["all_images_default_model"] = d;
  }

  // Spread against the subset size, when asked.
  if (!sizes.empty()) {
    LineFigure spread{"Spread of the subset calibrations against the subset size", "images per subset",
                      "standard deviation (px)", {}, {{"fx", {}}, {"fy", {}}, {"cx", {}}, {"cy", {}}}, true};
    json rows = json::array();
    std::ostringstream csv;
    csv << "size,runs_kept";
    for (int c = 0; c < kTrueIntrinsicsColumns; ++c) csv << "," << names[c] << "_std";
    csv << "\n";
    for (int n : sizes) {
      TrueIntrinsicsOptions on = o;
      on.subset_size = n;
      Info("subset size " + std::to_string(n));
      const auto rn = EstimateTrueIntrinsics(views, w, h, on);
      spread.x.push_back(n);
      for (int c = 1; c <= 4; ++c) spread.series[c - 1].second.push_back(rn.fits[c].std);
      json row = {{"size", n}, {"runs_kept", rn.runs_kept}};
      csv << n << "," << rn.runs_kept;
      for (int c = 0; c < kTrueIntrinsicsColumns; ++c) {
        row[std::string(names[c]) + "_std"] = rn.fits[c].std;
        csv << "," << rn.fits[c].std;
      }
      csv << "\n";
      rows.push_back(row);
    }
    summary["spread_vs_size"] = rows;
    outputs.Write(a.out_dir + "/spread_vs_size.csv", csv.str());
    std::string error;
    if (!WriteLineFigure(&outputs, a.out_dir, "spread_vs_size", spread, &error)) Info("figure skipped: " + error);
  }

  summary["report_kind"] = "experiment-true-intrinsics";
  summary["run_values"] = json::object();
  for (int c = 0; c < kTrueIntrinsicsColumns; ++c) {
    std::vector<double> kept;
    for (size_t i = 0; i < r.runs.size(); ++i)
      if (r.kept[i]) kept.push_back(r.runs[i][c]);
    summary["run_values"][names[c]] = kept;
  }
  if (!a.report.empty()) outputs.Write(a.report, ReportHtml(summary, ReportOptions()));
  outputs.Write(a.out_dir + "/runs.csv", RunsCsv(r));
  outputs.Write(a.out_dir + "/summary.json", FiniteJsonText(summary) + "\n");
  outputs.Write(a.out_dir + "/camera.yaml",
                EstimatedCameraToOpenCVYaml(r.camera,
                                                  pattern,
                                                  "true intrinsics: means of " + std::to_string(r.runs_kept) +
                                                      " subset calibrations of " + std::to_string(a.size) +
                                                      " images, model " + model,
                                                  mean_std_dev, std_dev_method));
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
  std::printf("model of every run: %s\n", model.c_str());
  std::printf("%-4s %16s %12s %12s   %16s %12s", "", "true (mean)", "subset std", "mean's std", "all images",
              "its std dev");
  if (!a.full_model) std::printf("   %16s %12s", "default model", "its std dev");
  std::printf("\n");
  for (int c = 1; c < kTrueIntrinsicsColumns; ++c) {
    std::printf("%-4s %16.6f %12.6f %12.6f   %16.6f %12.6f", names[c], r.fits[c].mean, r.fits[c].std,
                mean_std_dev[c - 1], all.camera.params()[c - 1], all.std_dev[c - 1]);
    if (!a.full_model) std::printf("   %16.6f %12.6f", default_all.camera.params()[c - 1], default_all.std_dev[c - 1]);
    std::printf("\n");
  }
  std::printf("mean's std: the subsets' spread x sqrt(%d / %zu images) (one calibration's precision on all images)\n",
              a.size, views.size());
  if (!a.full_model)
    std::printf("the flat model puts fx %+.2f px, cx %+.2f px, cy %+.2f px from the default model (board bow %.3f, "
                "%.3f %s; corner rejection) on all images: the model, not the noise; --full-model runs the default\n",
                r.fits[1].mean - default_all.camera.fx(), r.fits[3].mean - default_all.camera.cx(),
                r.fits[4].mean - default_all.camera.cy(), default_all.board_warp.x(), default_all.board_warp.y(),
                pattern.unit.c_str());
  std::printf("%d runs kept, %d dropped, %zu failed; written %s (runs.csv, summary.json, camera.yaml, figures)\n",
              r.runs_kept, r.runs_dropped, r.failures.size(), a.out_dir.c_str());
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
