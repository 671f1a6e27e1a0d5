// flexvi experiment handeye-outliers: hand-eye outlier elimination by precision
// assessment, its threshold sweep, and the classic alternatives on the same poses.
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "common.h"
#include "range_validator.h"
#include "flexvi/report/report.h"
#include "flexvi/core/finite_check.h"
#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/output_set.h"
#include "flexvi/experiments/handeye_outliers.h"
#include "flexvi/io/experiment_json.h"
#include "flexvi/report/figures.h"

namespace flexvi::app {

namespace {

struct HandEyeOutliersArgs {
  std::string poses;
  std::vector<std::string> evaluate;
  std::string out_dir;
  std::string report;
  std::string thresholds;  // a:b:step
  std::string setup = "eye-in-hand";
  std::string method = "park";
  uint64_t seed = 1;
  bool reject_poses = false;
};

// Each threshold costs a hand-eye solve over the movements it keeps.
constexpr double kMaxThresholds = 1000;

std::vector<double> ParseRange(const std::string& text) {
  double a = 0, b = 0, step = 0;
  char c1 = 0, c2 = 0;
  std::istringstream in(text);
  Require(static_cast<bool>(in >> a >> c1 >> b >> c2 >> step) && c1 == ':' && c2 == ':' && std::isfinite(a) &&
              std::isfinite(b) && std::isfinite(step) && step > 0 && b >= a && (in >> std::ws).eof(),
          "--thresholds '" + text + "' is not from:to:step with finite numbers, to >= from and step > 0 (e.g. 0.2:3:0.1)");
  // Counted before any is built, so that a tiny step fails at once instead of filling memory.
  const double count = std::floor((b - a) / step + 1e-9) + 1;
  Require(count <= kMaxThresholds, "--thresholds '" + text + "' gives " + std::to_string(static_cast<long long>(
                                                                                 std::min(count, 9e18))) +
                                       " thresholds; the limit is 1000 (each one is a hand-eye solve): use a larger step");
  std::vector<double> out;
  for (int k = 0; k < static_cast<int>(count); ++k) out.push_back(a + k * step);
  return out;
}

void Run(const HandEyeOutliersArgs& a) {
  OutputSet outputs;  // the folder appears at the end, with every file
  outputs.AddFolder(a.out_dir);
  if (!a.report.empty()) outputs.AddFile(a.report);
  HandEyeOutlierOptions o;
  o.handeye.setup = a.setup == "eye-in-hand" ? HandEyeSetup::kEyeInHand : HandEyeSetup::kEyeToHand;
  o.solver = ParseHandEyeMethod(a.method);
  o.seed = a.seed;
  o.reject_poses = a.reject_poses;
  o.progress = [](const std::string& stage, size_t done, size_t total) { Progress(stage, done, total); };
  if (!a.thresholds.empty()) o.thresholds = ParseRange(a.thresholds);
  const PoseSet poses = LoadPoseSet(a.poses);
  std::vector<PoseSet> others;
  for (const auto& f : a.evaluate) others.push_back(LoadPoseSet(f));
  const HandEyeOutlierResult r = EliminateHandEyeOutliers(poses, o, others);
  for (const auto& n : r.notes) Info(n);

  LineFigure sum{"Precision of T_base_target against the threshold", "threshold d_max (" + poses.unit + ")",
                 "Var_sum (" + poses.unit + "^2)", {}, {{"after elimination", {}}, {"before (all movements)", {}}}, false};
  LineFigure parts{"Translation variance of T_base_target per axis", "threshold d_max (" + poses.unit + ")",
                   "variance (" + poses.unit + "^2)", {}, {{"x", {}}, {"y", {}}, {"z", {}}}, false};
  for (const auto& row : r.sweep) {
    if (row.skipped) continue;
    sum.x.push_back(row.threshold);
    sum.series[0].second.push_back(row.var_sum);
    sum.series[1].second.push_back(r.var_sum_before);
    parts.x.push_back(row.threshold);
    for (int k = 0; k < 3; ++k) parts.series[k].second.push_back(row.variance[k]);
  }
  std::vector<std::string> evaluated;
  for (const auto& f : a.evaluate) evaluated.push_back(std::filesystem::path(f).filename().string());
  const std::string table = HandEyeOutliersComparisonMarkdown(r, poses.unit, evaluated);
  const nlohmann::json summary = HandEyeOutliersSummaryJson(r, poses.unit, a.method);
  const auto& cv = r.cross_validation;
  if (!a.report.empty()) outputs.Write(a.report, ReportHtml(summary, ReportOptions()));
  outputs.Write(a.out_dir + "/sweep.csv", HandEyeOutliersSweepCsv(r));
  outputs.Write(a.out_dir + "/comparison.md", table);
  outputs.Write(a.out_dir + "/summary.json", FiniteJsonText(summary) + "\n");
  std::string error;
  WriteLineFigure(&outputs, a.out_dir, "var_sum_vs_threshold", sum, &error, false);
  WriteLineFigure(&outputs, a.out_dir, "variance_components_vs_threshold", parts, &error, false);
  if (!RenderFigures(&outputs, a.out_dir, {"var_sum_vs_threshold", "variance_components_vs_threshold"}, &error))
    Info("figures skipped: " + error);
  outputs.Commit();
  std::printf("Var_sum over all %zu poses %.4f -> %.4f %s^2 at threshold %.4g %s (%zu of %zu movements kept)\n",
              poses.T_base_flange.size(), r.var_sum_before, r.var_sum_after, poses.unit.c_str(), r.optimal_threshold,
              poses.unit.c_str(), r.kept_movements.size(), r.movement_pairs.size());
  // On stdout beside the figure it qualifies, and on stderr with every warning.
  const std::vector<std::string> warnings = HandEyeOutliersWarnings(r);
  for (const auto& w : warnings) std::printf("warning: %s\n", w.c_str());
  if (r.pose_rejection.computed)
    std::printf("pose rejection (a separate method): %zu poses dropped, Var_sum %.4f over the %zu kept, %.4f over all\n",
                r.pose_rejection.rejected_poses.size(), r.pose_rejection.var_sum_kept,
                poses.T_base_flange.size() - r.pose_rejection.rejected_poses.size(), r.pose_rejection.var_sum_all);
  for (size_t k = 0; k < cv.held_out_msd.size(); ++k)
    std::printf("held out (%d-fold): %s: mean %.4f, median %.4f %s^2\n", cv.folds, cv.held_out_msd[k].first.c_str(),
                cv.held_out_msd[k].second, cv.held_out_median[k].second, poses.unit.c_str());
  std::printf("%s", table.c_str());
  PrintWarnings(warnings);
}

}  // namespace

void AddExperimentHandEyeOutliers(CLI::App* experiment) {
  auto args = std::make_shared<HandEyeOutliersArgs>();
  auto* cmd = experiment->add_subcommand("handeye-outliers", "hand-eye outlier elimination by precision assessment");
  cmd->add_option("--poses", args->poses, "pose file (as for calibrate handeye)")->required();
  cmd->add_option("--evaluate", args->evaluate, "further pose files of the same rig: Var_sum out of sample");
  cmd->add_option("--out", args->out_dir, "output folder")->required();
  cmd->add_option("--report", args->report, "also write an HTML report (one self-contained file)");
  cmd->add_option("--thresholds", args->thresholds, "sweep from:to:step (pose unit); default: automatic");
  cmd->add_option("--setup", args->setup, "eye-in-hand | eye-to-hand")->check(CLI::IsMember({"eye-in-hand", "eye-to-hand"}))->capture_default_str();
  cmd->add_option("--method", args->method, "movement solver: park | tsai | horaud | andreff | daniilidis")
      ->check(CLI::IsMember({"park", "tsai", "horaud", "andreff", "daniilidis"}))->capture_default_str();
  cmd->add_option("--seed", args->seed, "RANSAC seed")->check(SeedNumber())->capture_default_str();
  cmd->add_flag("--reject-poses", args->reject_poses,
                "also drop poses left without kept movements and leave them out of Var_sum (reported apart)");
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
