// Reports a person reads in a browser: one self-contained HTML file per result (figures
// inline as SVG, drawn by gnuplot; no network, no JavaScript), built from the result's
// JSON (what `--json` prints, with the fields the report draws added by the Add*ReportData
// functions), so that `flexvi report RESULT.json` draws the same page later.
//
// The result JSON's "report_kind" says which report: camera, stereo, handeye,
// experiment-true-intrinsics, experiment-handeye-outliers, experiment-stereo-repeatability,
// compare-camera, compare-stereo.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "flexvi/calib/corner_residuals.h"
#include "flexvi/calib/mono_calibration.h"
#include "flexvi/calib/projection_uncertainty.h"
#include "flexvi/calib/stereo_calibration.h"
#include "flexvi/report/plot.h"

namespace flexvi {

struct ReportOptions {
  PlotOptions plot;            // gnuplot and the figures' size
  int grid_columns = 20;       // cells across the image in the maps (rows follow the aspect)
  double flag_view_factor = 3; // for the bar chart's reference line: views above this x the median
  bool figures = true;         // false: no gnuplot run, a note in place of each figure
  bool read_images = true;     // false: the images a result names are not read (a note instead)
  void Check() const;
};

// Adds to `result` (CameraCalibrationJson's object) what the camera report draws:
// report_kind, each used view's corners (pixel and residual, predicted minus observed, from
// `residuals`) and board pose, the rejected corners' pixels and residuals, the target's
// extent, the intrinsics' covariance, and the projection uncertainty maps. It computes
// nothing: `residuals` (CameraCornerResiduals) and `uncertainty` (CameraProjectionUncertainty)
// are the result's (ops/calibrate_camera.h). `views` are those given to CalibrateCamera.
void AddCameraReportData(const MonoCalibrationResult& r, const std::vector<ViewObservations>& views,
                         const CornerResiduals& residuals, const ProjectionUncertainty& uncertainty,
                         nlohmann::json* result);

// "projection_uncertainty" of a result JSON: {computed: true, method, maps: [{label,
// at_infinity, distance (null at infinity), cols, rows, std_dev_px: rows of cells, null
// where the pixel does not unproject}]} or {computed: false, reason}.
nlohmann::json ProjectionUncertaintyJson(const ProjectionUncertainty& u);

// Adds to a stereo result JSON what the stereo report draws: report_kind, and per camera
// (report_cameras.left/right) the used pairs' corners and residuals under one rigid board
// pose a pair (RigidPairRms's, without the bow), as for a camera, and each camera's
// projection uncertainty maps (StereoProjectionUncertainty under `map_options`).
void AddStereoReportData(const StereoCalibrationResult& r, const std::vector<StereoPairObservations>& pairs,
                         const ProjectionUncertaintyOptions& map_options, nlohmann::json* result);

// Adds to a hand-eye result JSON (with its "movements", pose indices i, j) what the
// hand-eye report draws: report_kind, and each movement's rotation vector (degrees) of
// inverse(T_base_flange_i) T_base_flange_j, the robot's motion in the flange frame.
void AddHandEyeReportData(const std::vector<Rigid3>& T_base_flange, nlohmann::json* result);

// The HTML page of a result. Throws flexvi::Error when the JSON is not a result flexvi
// wrote: the whole result is checked against its kind's schema first (report/result_schema.h),
// and the one-line message names the first field that does not fit.
std::string ReportHtml(const nlohmann::json& result, const ReportOptions& options);

}  // namespace flexvi

#include "flexvi/calib/compare_calibrations.h"

namespace flexvi {

// The comparison results as JSON (report_kind compare-camera / compare-stereo): the
// figures, the rotation and the per-pixel map; `a_name`, `b_name` name the inputs.
nlohmann::json CameraDifferenceJson(const ProjectionDifference& d, const Camera& a, const std::string& a_name,
                                    const std::string& b_name);
nlohmann::json StereoDifferenceJson(const StereoDifference& d, const StereoRig& a, const std::string& a_name,
                                    const std::string& b_name, const std::string& unit);

}  // namespace flexvi
