// flexvi experiment handeye-outliers: hand-eye outlier elimination by precision
// assessment, its threshold sweep, and the classic alternatives on the same poses.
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
#include "flexvi/experiments/handeye_outliers.h"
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

  std::ostringstream csv;
  csv.precision(10);
  csv << "threshold,movements_kept,poses_kept,skipped,var_x,var_y,var_z,var_sum,var_sum_kept_poses\n";
  LineFigure sum{"Precision of T_base_target against the threshold", "threshold d_max (" + poses.unit + ")",
                 "Var_sum (" + poses.unit + "^2)", {}, {{"after elimination", {}}, {"before (all movements)", {}}}, false};
  LineFigure parts{"Translation variance of T_base_target per axis", "threshold d_max (" + poses.unit + ")",
                   "variance (" + poses.unit + "^2)", {}, {{"x", {}}, {"y", {}}, {"z", {}}}, false};
  for (const auto& row : r.sweep) {
    csv << row.threshold << "," << row.movements_kept << "," << row.poses_kept << "," << row.skipped << ","
        << row.variance.x() << "," << row.variance.y() << "," << row.variance.z() << "," << row.var_sum << ","
        << row.var_sum_kept << "\n";
    if (row.skipped) continue;
    sum.x.push_back(row.threshold);
    sum.series[0].second.push_back(row.var_sum);
    sum.series[1].second.push_back(r.var_sum_before);
    parts.x.push_back(row.threshold);
    for (int k = 0; k < 3; ++k) parts.series[k].second.push_back(row.variance[k]);
  }
  using nlohmann::json;
  json comparison = json::array();
  std::ostringstream table;
  table << "| method | movements kept | Var_sum, all poses (" << poses.unit << "^2)";
  for (const auto& f : a.evaluate) table << " | on " << std::filesystem::path(f).filename().string();
  table << " |\n|---|---|---|";
  for (size_t k = 0; k < a.evaluate.size(); ++k) table << "---|";
  table << "\n";
  for (const auto& c : r.comparison) {
    comparison.push_back({{"method", c.name}, {"movements_kept", c.movements_kept}, {"var_sum_all_poses", c.var_sum},
                          {"var_sum_out_of_sample", c.var_sum_other}, {"T_flange_camera", MatrixJson(c.X.Matrix())}});
    table << "| " << c.name << " | " << c.movements_kept << " | " << c.var_sum;
    for (double v : c.var_sum_other) table << " | " << v;
    table << " |\n";
  }
  json movements = json::array();
  for (size_t i = 0; i < r.movement_translation.size(); ++i)
    movements.push_back({{"translation", r.movement_translation[i]}, {"rotation_deg", r.movement_rotation_deg[i]}});
  const auto& cv = r.cross_validation;
  json held_out = json::array();
  for (size_t k = 0; k < cv.held_out_msd.size(); ++k)
    held_out.push_back({{"method", cv.held_out_msd[k].first}, {"mean_squared_distance", cv.held_out_msd[k].second},
                        {"median_squared_distance", cv.held_out_median[k].second}});
  json summary = {{"var_sum_definition", "sum of the per-axis translation variances (n - 1) of T_base_target = G_i X V_i over every pose"},
                  {"optimal_threshold", r.optimal_threshold},
                  {"var_sum_before", r.var_sum_before},
                  {"var_sum_after", r.var_sum_after},
                  {"movements_kept", r.kept_movements.size()},
                  {"poses_without_kept_movements", r.poses_without_movements},
                  {"T_flange_camera", MatrixJson(r.X_after.Matrix())},
                  {"T_flange_camera_before", MatrixJson(r.X_before.Matrix())},
                  {"cross_validation", {{"folds", cv.folds}, {"held_out_poses", cv.held_out_poses},
                                        {"score", "squared distance of a held-out pose's T_base_target from the training poses' mean"},
                                        {"methods", held_out}, {"notes", cv.notes}}},
                  {"unit", poses.unit},
                  {"solver", a.method},
                  {"comparison", comparison},
                  {"movement_misfit", movements},
                  {"notes", r.notes}};
  if (r.pose_rejection.computed)
    summary["pose_rejection"] = {{"method", "poses without kept movements dropped and left out of Var_sum"},
                                 {"threshold", r.pose_rejection.threshold},
                                 {"movements_kept", r.pose_rejection.movements_kept},
                                 {"rejected_poses", r.pose_rejection.rejected_poses},
                                 {"var_sum_kept_poses", r.pose_rejection.var_sum_kept},
                                 {"var_sum_all_poses", r.pose_rejection.var_sum_all},
                                 {"var_sum_out_of_sample", r.pose_rejection.var_sum_other},
                                 {"T_flange_camera", MatrixJson(r.pose_rejection.X.Matrix())}};
  summary["report_kind"] = "experiment-handeye-outliers";
  summary["sweep"] = json::array();
  for (const auto& row : r.sweep)
    if (!row.skipped)
      summary["sweep"].push_back({{"threshold", row.threshold}, {"movements_kept", row.movements_kept},
                                  {"var_sum", row.var_sum},
                                  {"variance", {row.variance.x(), row.variance.y(), row.variance.z()}}});
  if (!a.report.empty()) outputs.Write(a.report, ReportHtml(summary, ReportOptions()));
  outputs.Write(a.out_dir + "/sweep.csv", csv.str());
  outputs.Write(a.out_dir + "/comparison.md", table.str());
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
  if (r.pose_rejection.computed)
    std::printf("pose rejection (a separate method): %zu poses dropped, Var_sum %.4f over the %zu kept, %.4f over all\n",
                r.pose_rejection.rejected_poses.size(), r.pose_rejection.var_sum_kept,
                poses.T_base_flange.size() - r.pose_rejection.rejected_poses.size(), r.pose_rejection.var_sum_all);
  for (size_t k = 0; k < cv.held_out_msd.size(); ++k)
    std::printf("held out (%d-fold): %s: mean %.4f, median %.4f %s^2\n", cv.folds, cv.held_out_msd[k].first.c_str(),
                cv.held_out_msd[k].second, cv.held_out_median[k].second, poses.unit.c_str());
  std::printf("%s", table.str().c_str());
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
  cmd->add_option("--seed", args->seed, "RANSAC seed")->capture_default_str();
  cmd->add_flag("--reject-poses", args->reject_poses,
                "also drop poses left without kept movements and leave them out of Var_sum (reported apart)");
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
