// What the experiments write: `experiment true-intrinsics`'s summary.json, runs.csv,
// spread_vs_size.csv and camera.yaml (the Python module returns the same summary).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "flexvi/pipeline/true_intrinsics_experiment.h"

namespace flexvi {

// The summary: the fits, the calibration on all images, the spread against the subset
// size, and the kept runs' values (for the report, report_kind "experiment-true-intrinsics").
nlohmann::json TrueIntrinsicsSummaryJson(const TrueIntrinsicsExperiment& e);
// One row a run (rms fx fy ... k3, kept 0/1); a failed run's values are empty fields.
std::string TrueIntrinsicsRunsCsv(const TrueIntrinsicsResult& r);
// size, runs_kept, then each column's std; empty when no sizes were asked for.
std::string SubsetSizeSpreadCsv(const TrueIntrinsicsExperiment& e);
// The fitted means as an OpenCV camera file, with the means' std devs.
std::string TrueIntrinsicsCameraYaml(const TrueIntrinsicsExperiment& e);

}  // namespace flexvi
