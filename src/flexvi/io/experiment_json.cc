#include "flexvi/io/experiment_json.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <vector>

#include "flexvi/io/camera_yaml.h"
#include "flexvi/io/json_values.h"

namespace flexvi {

using nlohmann::json;

std::vector<std::string> TrueIntrinsicsWarnings(const TrueIntrinsicsExperiment& e) {
  std::vector<std::string> w;
  for (const auto& x : e.all_images.warnings) w.push_back("all images: " + x);
  const TrueIntrinsicsResult& r = e.result;
  if (!r.failures.empty())
    w.push_back(std::to_string(r.failures.size()) + " of " + std::to_string(r.runs.size()) +
                " subset calibrations failed and are left out (summary.json's failures say why)");
  return w;
}

std::string PosesWithoutMovementsText(const std::vector<int>& poses) {
  if (poses.empty()) return "";
  std::string list;
  for (size_t k = 0; k < poses.size(); ++k)
    list += (k == 0 ? "" : k + 1 == poses.size() ? " and " : ", ") + std::to_string(poses[k]);
  return (poses.size() == 1 ? "pose " + list + " is" : "poses " + list + " are") +
         " left without any kept movement";
}

std::vector<std::string> HandEyeOutliersWarnings(const HandEyeOutlierResult& r) {
  std::vector<std::string> w;
  if (!r.poses_without_movements.empty()) {
    char buf[120];
    std::snprintf(buf, sizeof(buf), " at the threshold %.4g", r.optimal_threshold);
    w.push_back(PosesWithoutMovementsText(r.poses_without_movements) + buf +
                ": X does not rest on them, yet they count in Var_sum over all poses" +
                (r.pose_rejection.computed ? " (pose rejection drops them)" : " (--reject-poses drops them)"));
  }
  return w;
}

json TrueIntrinsicsSummaryJson(const TrueIntrinsicsExperiment& e) {
  const TrueIntrinsicsResult& r = e.result;
  const MonoCalibrationResult& all = e.all_images;
  const auto& names = TrueIntrinsicsColumnNames();
  json params = json::object(), all_json = json::object();
  for (int c = 0; c < kTrueIntrinsicsColumns; ++c) {
    params[names[c]] = {{"mean", r.fits[c].mean}, {"std", r.fits[c].std}, {"runs_kept", r.runs_kept},
                        {"runs_dropped", r.runs_dropped}, {"times_outside_band", r.fits[c].outside}};
    if (c == 0) continue;
    all_json[names[c]] = {{"value", all.camera.params()[c - 1]}, {"std_dev", all.std_dev[c - 1]}};
    params[names[c]]["std_dev_of_mean"] = r.fits[c].std_of_mean;
  }
  all_json["rms"] = all.rms_px;
  json summary = {{"subset_size", e.choices.size},
                  {"runs", r.runs.size()},
                  {"seed", e.choices.seed},
                  {"model", e.choices.ModelName()},
                  {"std_dev_of_mean_method", r.std_of_mean_method},
                  {"subset_start", r.subset_start},
                  {"views", e.views},
                  {"runs_kept", r.runs_kept},
                  {"runs_dropped", r.runs_dropped},
                  {"runs_failed", r.failures.size()},
                  {"failures", r.failures},
                  {"rejection_rounds", r.rounds},
                  {"parameters", params},
                  {"all_images", all_json},
                  {"all_images_std_dev_method", e.all_images.std_dev_method},
                  {"unit", e.pattern.unit},
                  {"warnings", TrueIntrinsicsWarnings(e)}};
  if (e.default_all) {
    json d = json::object();
    for (int c = 1; c < kTrueIntrinsicsColumns; ++c)
      d[names[c]] = {{"value", e.default_all->camera.params()[c - 1]}, {"std_dev", e.default_all->std_dev[c - 1]}};
    d["rms"] = e.default_all->rms_px;
    d["board_warp"] = {e.default_all->board_warp.x(), e.default_all->board_warp.y()};
    summary["all_images_default_model"] = d;
  }
  if (!e.spread.empty()) {
    json rows = json::array();
    for (const auto& s : e.spread) {
      json row = {{"size", s.size}, {"runs_kept", s.runs_kept}};
      for (int c = 0; c < kTrueIntrinsicsColumns; ++c) row[std::string(names[c]) + "_std"] = s.std[c];
      rows.push_back(row);
    }
    summary["spread_vs_size"] = rows;
  }
  summary["report_kind"] = "experiment-true-intrinsics";
  summary["run_values"] = json::object();
  for (int c = 0; c < kTrueIntrinsicsColumns; ++c) {
    std::vector<double> kept;
    for (size_t i = 0; i < r.runs.size(); ++i)
      if (r.kept[i]) kept.push_back(r.runs[i][c]);
    summary["run_values"][names[c]] = kept;
  }
  return summary;
}

std::string TrueIntrinsicsRunsCsv(const TrueIntrinsicsResult& r) {
  std::ostringstream s;
  s.precision(12);
  const auto& names = TrueIntrinsicsColumnNames();
  for (int c = 0; c < kTrueIntrinsicsColumns; ++c) s << (c ? "," : "") << names[c];
  s << ",kept\n";
  for (size_t i = 0; i < r.runs.size(); ++i) {
    // A failed run's fields are left empty (no value), never "nan".
    for (int c = 0; c < kTrueIntrinsicsColumns; ++c) {
      if (c) s << ",";
      if (std::isfinite(r.runs[i][c])) s << r.runs[i][c];
    }
    s << "," << static_cast<int>(r.kept[i]) << "\n";
  }
  return s.str();
}

std::string SubsetSizeSpreadCsv(const TrueIntrinsicsExperiment& e) {
  if (e.spread.empty()) return "";
  const auto& names = TrueIntrinsicsColumnNames();
  std::ostringstream csv;
  csv.precision(12);
  csv << "size,runs_kept";
  for (int c = 0; c < kTrueIntrinsicsColumns; ++c) csv << "," << names[c] << "_std";
  csv << "\n";
  for (const auto& s : e.spread) {
    csv << s.size << "," << s.runs_kept;
    for (int c = 0; c < kTrueIntrinsicsColumns; ++c) csv << "," << s.std[c];
    csv << "\n";
  }
  return csv.str();
}

std::string TrueIntrinsicsCameraYaml(const TrueIntrinsicsExperiment& e) {
  std::vector<double> mean_std_dev;
  for (int c = 1; c < kTrueIntrinsicsColumns; ++c) mean_std_dev.push_back(e.result.fits[c].std_of_mean);
  return EstimatedCameraToOpenCVYaml(e.result.camera, e.pattern,
                                     "true intrinsics: means of " + std::to_string(e.result.runs_kept) +
                                         " subset calibrations of " + std::to_string(e.choices.size) +
                                         " images, model " + e.choices.ModelName(),
                                     mean_std_dev, e.result.std_of_mean_method);
}

namespace {
template <size_t N>
json Array(const std::array<double, N>& a) {
  return json(std::vector<double>(a.begin(), a.end()));
}
}  // namespace

json StereoRepeatabilitySummaryJson(const StereoRepeatabilityResult& r, int runs, const RepeatableStereoOptions& o,
                                    size_t pairs_available, const std::string& unit) {
  json summary = {
      {"runs", runs},
      {"subsets", o.num_subsets},
      {"subset_size", o.subset_size},
      {"seed", o.seed},
      {"pairs_available", pairs_available},
      {"F_variance", {{"repeatable", Array(r.F_variance_repeatable)}, {"plain", Array(r.F_variance_plain)}}},
      {"R_variance", {{"repeatable", Array(r.R_variance_repeatable)}, {"plain", Array(r.R_variance_plain)}}},
      {"T_variance", {{"repeatable", Array(r.T_variance_repeatable)}, {"plain", Array(r.T_variance_plain)}}},
      {"F_normalisation", "F33 = 1; elements row-major"},
      {"unit", unit},
      {"warnings", json::array()}};  // none of its own (failed runs fail the experiment)
  summary["report_kind"] = "experiment-stereo-repeatability";
  for (const auto* set : {&r.repeatable, &r.plain}) {
    std::vector<double> mean(9, 0.0);
    for (const auto& run : *set)
      for (int i = 0; i < 9; ++i) mean[i] += run.F[i] / set->size();
    summary["F_mean"][set == &r.repeatable ? "repeatable" : "plain"] = mean;
  }
  return summary;
}

std::string StereoRepeatabilityRunsCsv(const StereoRepeatabilityResult& r) {
  std::ostringstream csv;
  csv.precision(12);
  csv << "kind,run";
  for (int i = 0; i < 9; ++i) csv << ",F" << i / 3 + 1 << i % 3 + 1;
  for (int i = 0; i < 9; ++i) csv << ",R" << i / 3 + 1 << i % 3 + 1;
  csv << ",T1,T2,T3\n";
  for (const auto* set : {&r.repeatable, &r.plain})
    for (size_t k = 0; k < set->size(); ++k) {
      csv << (set == &r.repeatable ? "repeatable" : "plain") << "," << k;
      for (double v : (*set)[k].F) csv << "," << v;
      for (double v : (*set)[k].R) csv << "," << v;
      for (double v : (*set)[k].T) csv << "," << v;
      csv << "\n";
    }
  return csv.str();
}

json HandEyeOutliersSummaryJson(const HandEyeOutlierResult& r, const std::string& unit, const std::string& solver) {
  json comparison = json::array();
  for (const auto& c : r.comparison)
    comparison.push_back({{"method", c.name}, {"movements_kept", c.movements_kept}, {"var_sum_all_poses", c.var_sum},
                          {"var_sum_out_of_sample", c.var_sum_other}, {"T_flange_camera", MatrixJson(c.X.Matrix())}});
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
                  {"unit", unit},
                  {"solver", solver},
                  {"comparison", comparison},
                  {"movement_misfit", movements},
                  {"notes", r.notes},
                  {"warnings", HandEyeOutliersWarnings(r)}};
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
  return summary;
}

std::string HandEyeOutliersSweepCsv(const HandEyeOutlierResult& r) {
  std::ostringstream csv;
  csv.precision(10);
  csv << "threshold,movements_kept,poses_kept,skipped,var_x,var_y,var_z,var_sum,var_sum_kept_poses\n";
  for (const auto& row : r.sweep)
    csv << row.threshold << "," << row.movements_kept << "," << row.poses_kept << "," << row.skipped << ","
        << row.variance.x() << "," << row.variance.y() << "," << row.variance.z() << "," << row.var_sum << ","
        << row.var_sum_kept << "\n";
  return csv.str();
}

std::string HandEyeOutliersComparisonMarkdown(const HandEyeOutlierResult& r, const std::string& unit,
                                              const std::vector<std::string>& evaluated) {
  std::ostringstream table;
  table << "| method | movements kept | Var_sum, all poses (" << unit << "^2)";
  for (const auto& f : evaluated) table << " | on " << f;
  table << " |\n|---|---|---|";
  for (size_t k = 0; k < evaluated.size(); ++k) table << "---|";
  table << "\n";
  for (const auto& c : r.comparison) {
    table << "| " << c.name << " | " << c.movements_kept << " | " << c.var_sum;
    for (double v : c.var_sum_other) table << " | " << v;
    table << " |\n";
  }
  return table.str();
}

}  // namespace flexvi
