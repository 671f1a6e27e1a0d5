// flexvi calibrate camera: intrinsics and distortion from images of a target.
#include <algorithm>
#include <iostream>
#include <memory>

#include "common.h"
#include "option_binding.h"
#include "flexvi/core/finite_check.h"
#include "flexvi/calib/image_set_checks.h"
#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/output_set.h"
#include "flexvi/io/camera_yaml.h"
#include "flexvi/ops/calibrate_camera.h"
#include "flexvi/ops/calibrate_camera_json.h"
#include "flexvi/report/report.h"

namespace flexvi::app {

namespace {

struct CalibrateCameraArgs {
  ops::CalibrateCameraRequest request;  // --images, --pattern, detection, model, std dev, maps
  std::string output;
  std::string ros_output;
  std::string report;
  bool json = false;
};

// Detection progress as every command's (lines for sets of 20 images or more); the solve's
// stages are silent.
void CameraProgress(const std::string& stage, size_t done, size_t total) {
  if (stage != "calibrating" && stage != "bootstrap") DetectionProgress(stage, done, total);
}

void Run(const CalibrateCameraArgs& a) {
  OutputSet outputs;  // checked now, written together at the end
  outputs.AddFile(a.output);
  if (!a.ros_output.empty()) outputs.AddFile(a.ros_output);
  if (!a.report.empty()) outputs.AddFile(a.report);
  a.request.Check();
  const ops::CalibrateCameraResult result = ops::Run(a.request, CameraProgress);
  const CameraCalibrationRun& run = result.run;
  const MonoCalibrationResult& r = run.result;
  const Pattern& pattern = run.pattern;
  Info("calibrating from " + std::to_string(result.images_found) + " views (" +
       std::to_string(result.images - result.images_found) + " images without the target)");
  const nlohmann::json j = ops::ToJson(result);
  // Outputs are written only once everything succeeded, together.
  outputs.Write(a.output, CameraCalibrationToOpenCVYaml(r, pattern));
  if (!a.ros_output.empty()) outputs.Write(a.ros_output, CameraToRosCameraInfoYaml(r.camera, "camera"));
  // The JSON is built, and checked, before any file is committed.
  const std::string json_text = a.json ? FiniteJsonText(j) : std::string();
  if (!a.report.empty()) outputs.Write(a.report, ReportHtml(j, ReportOptions()));
  outputs.Commit();
  for (const auto& v : r.views)
    if (v.flagged) Info("view " + v.file + " flagged: " + v.flag_reason);
  PrintWarnings(result.warnings);
  if (a.json) {
    std::cout << json_text << "\n";
    return;
  }
  const auto& p = r.camera.params();
  std::printf("rms %.4f px over %d points in %zu views (%zu corners rejected)\n", r.rms_px,
              r.points_used, r.views.size(), r.rejected_points.size());
  const int n = 4 + NumDistortionCoefficients(r.camera.model());
  if (!r.std_dev_method.empty()) std::printf("std dev: %s; covariance's in brackets\n", r.std_dev_method.c_str());
  for (int i = 0; i < n; ++i) {
    std::printf("%-3s %14.6f", IntrinsicNames()[i], p[i]);
    if (r.std_dev_status[i] == StdDevStatus::kEstimated) {
      std::printf(" +- %.6f", r.std_dev[i]);
    } else if (!r.std_dev_method.empty()) {
      std::printf("    (%s)", StdDevStatusName(r.std_dev_status[i]));
    }
    if (r.std_dev_covariance_status[i] == StdDevStatus::kEstimated && r.std_dev_method.rfind("bootstrap", 0) == 0)
      std::printf("  [%.6f]", r.std_dev_covariance[i]);
    std::printf("\n");
  }
  if (r.board_warp_estimated)
    std::printf("board bow %.4f %.4f %s\n", r.board_warp.x(), r.board_warp.y(), pattern.unit.c_str());
  PrintCoverage(run.coverage);
  PrintProjectionUncertainty(j.at("projection_uncertainty"), pattern.unit);
  std::printf("written %s\n", a.output.c_str());
}

}  // namespace

void AddCalibrateCamera(CLI::App* calibrate) {
  auto args = std::make_shared<CalibrateCameraArgs>();
  auto* cmd = calibrate->add_subcommand("camera", "intrinsics and distortion of one camera");
  BindOptions(cmd, &args->request);
  cmd->add_option("-o,--output", args->output, "OpenCV YAML camera file to write")->required();
  cmd->add_option("--ros", args->ros_output, "also write a ROS camera_info YAML");
  cmd->add_option("--report", args->report, "also write an HTML report (one self-contained file)");
  cmd->add_flag("--json", args->json, "print the result as one JSON object on stdout");
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
