// What the experiments write: `experiment true-intrinsics`'s summary.json, runs.csv,
// spread_vs_size.csv and camera.yaml (the Python module returns the same summary).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "flexvi/experiments/handeye_outliers.h"
#include "flexvi/experiments/stereo_repeatability.h"
#include "flexvi/experiments/true_intrinsics_experiment.h"

namespace flexvi {

// Each experiment's warnings: its summary's top-level `warnings`, printed on stderr by the
// CLI and listed in the report's Summary. True intrinsics: the calibration on all images'
// own ("all images: ...") and the failed subset calibrations.
std::vector<std::string> TrueIntrinsicsWarnings(const TrueIntrinsicsExperiment& e);
// Hand-eye outliers: the poses left without any kept movement at the optimum (and, with
// pose rejection, dropped).
std::vector<std::string> HandEyeOutliersWarnings(const HandEyeOutlierResult& r);
// "pose 3 is" / "poses 3, 7 and 12 are" left without any kept movement, or "" for none.
std::string PosesWithoutMovementsText(const std::vector<int>& poses);

// The summary: the fits, the calibration on all images, the spread against the subset
// size, and the kept runs' values (for the report, report_kind "experiment-true-intrinsics").
nlohmann::json TrueIntrinsicsSummaryJson(const TrueIntrinsicsExperiment& e);
// One row a run (rms fx fy ... k3, kept 0/1); a failed run's values are empty fields.
std::string TrueIntrinsicsRunsCsv(const TrueIntrinsicsResult& r);
// size, runs_kept, then each column's std; empty when no sizes were asked for.
std::string SubsetSizeSpreadCsv(const TrueIntrinsicsExperiment& e);
// The fitted means as an OpenCV camera file, with the means' std devs.
std::string TrueIntrinsicsCameraYaml(const TrueIntrinsicsExperiment& e);

// `experiment stereo-repeatability`'s summary.json: the variances of F (F33 = 1), R and T
// over the runs, repeatable and plain, and F's means (report_kind
// "experiment-stereo-repeatability"). `pairs_available`: the pairs the runs drew from.
nlohmann::json StereoRepeatabilitySummaryJson(const StereoRepeatabilityResult& r, int runs,
                                              const RepeatableStereoOptions& options, size_t pairs_available,
                                              const std::string& unit);
// One row a run: kind (repeatable | plain), run, F11..F33, R11..R33, T1..T3.
std::string StereoRepeatabilityRunsCsv(const StereoRepeatabilityResult& r);

// `experiment handeye-outliers`'s summary.json (report_kind "experiment-handeye-outliers"):
// the optimum, Var_sum before and after, the sweep, the methods compared, cross-validation.
// `solver`: the movement solver's name.
nlohmann::json HandEyeOutliersSummaryJson(const HandEyeOutlierResult& r, const std::string& unit,
                                          const std::string& solver);
// One row a threshold of the sweep.
std::string HandEyeOutliersSweepCsv(const HandEyeOutlierResult& r);
// The methods compared as a Markdown table; `evaluated`: the further pose sets' names.
std::string HandEyeOutliersComparisonMarkdown(const HandEyeOutlierResult& r, const std::string& unit,
                                              const std::vector<std::string>& evaluated);

}  // namespace flexvi
