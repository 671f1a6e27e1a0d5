// flexvi calibrate stereo: both cameras and the rig's geometry from image pairs.
#include <algorithm>
#include <iostream>
#include <memory>
#include <optional>
#include <utility>

#include "common.h"
#include "flexvi/ops/calibrate_stereo.h"
#include "option_binding.h"
#include "flexvi/report/report.h"
#include "flexvi/core/error.h"
#include "flexvi/core/finite_check.h"
#include "flexvi/experiments/stereo_repeatability.h"
#include "flexvi/core/files.h"
#include "flexvi/core/output_set.h"
#include "flexvi/io/camera_yaml.h"
#include "flexvi/io/stereo_yaml.h"

namespace flexvi::app {

namespace {

struct CalibrateStereoArgs {
  StereoImageArgs images;
  std::string output;
  std::string report;
  std::string ros_left, ros_right;
  std::string left_camera, right_camera;  // with --fix-intrinsics
  bool json = false;
  ops::CalibrateStereoRequest request;  // the options (src/flexvi/ops/calibrate_stereo.h)
};

// "name value +- std [covariance's]", or the reason there is no std dev.
std::string WithStdDev(double value, double sd, double sd_covariance, StdDevStatus status,
                       StdDevStatus covariance_status, bool bootstrap) {
  char buf[160];
  std::snprintf(buf, sizeof(buf), "%.6g", value);
  std::string out = buf;
  if (status == StdDevStatus::kEstimated) {
    std::snprintf(buf, sizeof(buf), " +- %.3g", sd);
    out += buf;
  } else {
    out += std::string(" (std dev ") + StdDevStatusName(status) + ")";
  }
  if (bootstrap && covariance_status == StdDevStatus::kEstimated) {
    std::snprintf(buf, sizeof(buf), " [%.3g]", sd_covariance);
    out += buf;
  }
  return out;
}

void PrintStereoFigures(const StereoCalibrationResult& r, const std::string& unit) {
  const bool bootstrap = r.std_dev_method.rfind("bootstrap", 0) == 0;
  if (!r.std_dev_method.empty())
    std::printf("std dev: %s%s\n", r.std_dev_method.c_str(), bootstrap ? "; covariance's in brackets" : "");
  const Eigen::Vector3d rv = r.T_right_left.AxisAngle() * 180 / M_PI;
  const Eigen::Vector3d t = r.T_right_left.translation();
  const char* axes[3] = {"x", "y", "z"};
  std::printf("R as rotation vector (deg):");
  for (int k = 0; k < 3; ++k)
    std::printf("  %s %s", axes[k],
                WithStdDev(rv[k], r.rotation_std_deg[k], r.rotation_std_deg_covariance[k], r.rig_std_dev_status,
                           r.rig_std_dev_covariance_status, bootstrap).c_str());
  std::printf("\nT (%s):", unit.c_str());
  for (int k = 0; k < 3; ++k)
    std::printf("  %s %s", axes[k],
                WithStdDev(t[k], r.translation_std[k], r.translation_std_covariance[k], r.rig_std_dev_status,
                           r.rig_std_dev_covariance_status, bootstrap).c_str());
  std::printf("\nbaseline %s %s\n",
              WithStdDev(t.norm(), r.baseline_std, r.baseline_std_covariance, r.rig_std_dev_status,
                         r.rig_std_dev_covariance_status, bootstrap).c_str(),
              unit.c_str());
  for (const bool left : {true, false}) {
    const Camera& c = left ? r.left : r.right;
    const IntrinsicsStdDev& sd = left ? r.left_std_dev : r.right_std_dev;
    const IntrinsicsStdDev& cov = left ? r.left_std_dev_covariance : r.right_std_dev_covariance;
    std::printf("%s:", left ? "left " : "right");
    for (int i = 0; i < 4; ++i)
      std::printf("  %s %s", IntrinsicNames()[i],
                  WithStdDev(c.params()[i], sd.value[i], cov.value[i], sd.status[i], cov.status[i], bootstrap).c_str());
    std::printf("\n");
  }
}

void Run(const CalibrateStereoArgs& a) {
  OutputSet outputs;  // checked now, written together at the end
  outputs.AddFile(a.output);
  if (!a.report.empty()) outputs.AddFile(a.report);
  ProjectionUncertaintyOptions maps;
  maps.distances = a.request.uncertainty_distances;
  maps.Check();
  const Pattern pattern = Pattern::Parse(a.images.detection.pattern);
  for (const auto* f : {&a.ros_left, &a.ros_right})
    if (!f->empty()) {
      outputs.AddFile(*f);
      MetresPerUnit(pattern.unit);  // ROS files are in metres: a unit we cannot convert fails now
    }
  StereoCalibrationChoices c = a.request.choices;
  c.threads = a.images.detection.request.threads;
  Require(!c.fix_intrinsics || (!a.left_camera.empty() && !a.right_camera.empty()),
          "--fix-intrinsics needs --left-camera and --right-camera (OpenCV YAML files)");
  Require(!c.repeatable || !c.fix_intrinsics, "--repeatable chooses the intrinsics itself: drop --fix-intrinsics");
  c.Check();
  std::optional<FixedStereoCameras> fixed;
  if (c.fix_intrinsics)
    fixed = FixedStereoCameras{ReadOpenCVCamera(a.left_camera), ReadOpenCVCamera(a.right_camera), a.left_camera,
                               a.right_camera};
  DetectedPairs d = DetectStereoPairs(a.images, pattern);
  for (const auto& f : d.unmatched) Info("no partner for " + f);
  if (c.repeatable)
    Info("repeatability-oriented: the best of " + std::to_string(c.subsets) + " subsets of " +
         std::to_string(c.subset_size) + " pairs");
  else if (!c.fix_intrinsics)
    Info("calibrating each camera on its " + std::to_string(d.pairs.size()) + " views, then the rig");
  const StereoCalibrationRun run = CalibrateStereoFromDetections(pattern, std::move(d), c, fixed);
  const StereoCalibrationResult& r = run.result;
  if (run.pairs_compared > 0)
    Info("pairs agreeing on the cameras' relative pose: " + std::to_string(run.pairs_agreeing) + " of " +
         std::to_string(run.pairs_compared));
  nlohmann::json j = StereoCalibrationJson(run);
  AddStereoReportData(r, run.detections.pairs, maps, &j);
  // The JSON is built, and checked, before any file is committed.
  const std::string json_text = a.json ? FiniteJsonText(j) : std::string();
  if (!a.report.empty()) outputs.Write(a.report, ReportHtml(j, ReportOptions()));
  outputs.Write(a.output, StereoToOpenCVYaml(r, run.rectification, pattern));
  const StereoRig rig = run.Rig();
  if (!a.ros_left.empty())
    outputs.Write(a.ros_left, StereoToRosCameraInfoYaml(rig, run.rectification, pattern.unit, true, "left"));
  if (!a.ros_right.empty())
    outputs.Write(a.ros_right, StereoToRosCameraInfoYaml(rig, run.rectification, pattern.unit, false, "right"));
  outputs.Commit();
  for (const auto& p : r.pairs)
    if (!p.used) Info("rejected pair " + p.left_file + " / " + p.right_file + ": " + p.reason);
  if (!r.metric_note.empty()) Info(r.metric_note);
  PrintWarnings(StereoRunWarnings(run));
  if (a.json) {
    std::cout << json_text << "\n";
    return;
  }
  std::printf("rms %.4f px, %d of %zu pairs used, baseline %.3f %s\n", r.rms_px, r.pairs_used, r.pairs.size(),
              r.T_right_left.translation().norm(), pattern.unit.c_str());
  if (r.focal_scale != 1.0)
    std::printf("metric depth: focal lengths scaled by %.5f; calibration pairs' mean neighbour-distance error "
                "%+.4f -> %+.4f %s\n",
                r.focal_scale, r.metric_bias_before, r.metric_bias_after, pattern.unit.c_str());
  PrintMetricCrossValidation(r.metric_cv, pattern.unit);
  PrintCoverage(run.left_coverage, "left");
  PrintCoverage(run.right_coverage, "right");
  PrintStereoFigures(r, pattern.unit);
  PrintProjectionUncertainty(j["report_cameras"]["left"]["projection_uncertainty"], pattern.unit, "left");
  PrintProjectionUncertainty(j["report_cameras"]["right"]["projection_uncertainty"], pattern.unit, "right");
  std::printf("written %s\n", a.output.c_str());
}

}  // namespace

void AddCalibrateStereo(CLI::App* calibrate) {
  auto args = std::make_shared<CalibrateStereoArgs>();
  auto* cmd = calibrate->add_subcommand("stereo", "both cameras of a stereo rig and their relative pose");
  args->images.Add(cmd);
  cmd->add_option("-o,--output", args->output, "stereo YAML (OpenCV keys M1 D1 M2 D2 R T E F R1 R2 P1 P2 Q)")->required();
  cmd->add_option("--ros-left", args->ros_left, "also write the left camera's ROS camera_info YAML (rectification R1, rectified P1, metres)");
  cmd->add_option("--ros-right", args->ros_right, "also write the right camera's ROS camera_info YAML (R2, P2 with Tx = -fx' baseline in metres)");
  BindOptions(cmd, &args->request);
  cmd->add_option("--left-camera", args->left_camera, "left camera file (OpenCV YAML)");
  cmd->add_option("--right-camera", args->right_camera, "right camera file (OpenCV YAML)");
  cmd->add_flag("--json", args->json, "print the result as one JSON object on stdout");
  cmd->add_option("--report", args->report, "also write an HTML report (one self-contained file)");
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
