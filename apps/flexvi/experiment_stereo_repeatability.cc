// flexvi experiment stereo-repeatability: the spread of F, R and T over repeated
// repeatability-oriented stereo calibrations, beside plain ones on random subsets.
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "common.h"
#include "flexvi/io/experiment_json.h"
#include "flexvi/report/report.h"
#include "flexvi/core/finite_check.h"
#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/output_set.h"
#include "flexvi/experiments/stereo_repeatability.h"
#include "flexvi/report/figures.h"

namespace flexvi::app {

namespace {

struct StereoRepeatabilityArgs {
  StereoImageArgs images;
  std::string out_dir;
  std::string report;
  int runs = 10;
  RepeatableStereoOptions options;
};

void Run(const StereoRepeatabilityArgs& a) {
  OutputSet outputs;  // the folder appears at the end, with every file
  outputs.AddFolder(a.out_dir);
  if (!a.report.empty()) outputs.AddFile(a.report);
  const Pattern pattern = Pattern::Parse(a.images.detection.pattern);
  const DetectedPairs d = DetectStereoPairs(a.images, pattern);
  RepeatableStereoOptions o = a.options;
  o.threads = a.images.detection.request.threads;
  Info("running " + std::to_string(a.runs) + " repeatable and " + std::to_string(a.runs) + " plain calibrations");
  const auto r = StereoRepeatabilityExperiment(d.pairs, d.width, d.height, a.runs, o);
  const nlohmann::json summary = StereoRepeatabilitySummaryJson(r, a.runs, o, d.pairs.size(), pattern.unit);
  if (!a.report.empty()) outputs.Write(a.report, ReportHtml(summary, ReportOptions()));
  outputs.Write(a.out_dir + "/runs.csv", StereoRepeatabilityRunsCsv(r));
  outputs.Write(a.out_dir + "/summary.json", FiniteJsonText(summary) + "\n");
  LineFigure f{"Variance of the elements of F (F33 = 1) over " + std::to_string(a.runs) + " runs",
               "element of F (row-major, 1..8)", "variance", {}, {{"repeatable", {}}, {"plain", {}}}, true};
  for (int i = 0; i < 8; ++i) {
    f.x.push_back(i + 1);
    f.series[0].second.push_back(std::max(1e-300, r.F_variance_repeatable[i]));
    f.series[1].second.push_back(std::max(1e-300, r.F_variance_plain[i]));
  }
  std::string error;
  if (!WriteLineFigure(&outputs, a.out_dir, "F_variance", f, &error)) Info("figure skipped: " + error);
  outputs.Commit();
  std::printf("%-4s %14s %14s\n", "F", "repeatable", "plain");
  for (int i = 0; i < 8; ++i)
    std::printf("F%d%d  %14.4e %14.4e\n", i / 3 + 1, i % 3 + 1, r.F_variance_repeatable[i], r.F_variance_plain[i]);
  for (int i = 0; i < 3; ++i)
    std::printf("T%d   %14.4e %14.4e  (%s^2)\n", i + 1, r.T_variance_repeatable[i], r.T_variance_plain[i], pattern.unit.c_str());
  std::printf("written %s (runs.csv, summary.json, F_variance.png)\n", a.out_dir.c_str());
}

}  // namespace

void AddExperimentStereoRepeatability(CLI::App* experiment) {
  auto args = std::make_shared<StereoRepeatabilityArgs>();
  auto* cmd = experiment->add_subcommand("stereo-repeatability", "spread of repeatable vs plain stereo calibrations");
  args->images.Add(cmd);
  cmd->add_option("--out", args->out_dir, "output folder")->required();
  cmd->add_option("--report", args->report, "also write an HTML report (one self-contained file)");
  cmd->add_option("--runs", args->runs, "repetitions (different seeds)")->check(CLI::Range(2, 100000))->capture_default_str();
  cmd->add_option("--subsets", args->options.num_subsets, "subsets drawn per run (m)")->check(CLI::Range(1, 100000))->capture_default_str();
  cmd->add_option("--subset-size", args->options.subset_size, "pairs per subset (n)")->check(CLI::Range(3, 100000))->capture_default_str();
  cmd->add_option("--seed", args->options.seed, "first seed")->capture_default_str();
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
