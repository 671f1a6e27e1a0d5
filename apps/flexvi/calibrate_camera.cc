// flexvi calibrate camera: intrinsics and distortion from images of a target.
#include <algorithm>
#include <iostream>
#include <memory>

#include "common.h"
#include "flexvi/core/finite_check.h"
#include "flexvi/calib/image_set_checks.h"
#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/output_set.h"
#include "flexvi/io/camera_yaml.h"
#include "flexvi/report/report.h"

namespace flexvi::app {

namespace {

struct CalibrateCameraArgs {
  DetectionArgs detection;
  std::string output;
  std::string ros_output;
  std::string report;
  bool json = false;
  CameraCalibrationChoices choices;
  std::vector<double> uncertainty_distances;  // besides the boards' median distance and infinity
};

void Run(const CalibrateCameraArgs& a) {
  OutputSet outputs;  // checked now, written together at the end
  outputs.AddFile(a.output);
  if (!a.ros_output.empty()) outputs.AddFile(a.ros_output);
  if (!a.report.empty()) outputs.AddFile(a.report);
  ProjectionUncertaintyOptions maps;
  maps.distances = a.uncertainty_distances;
  maps.Check();
  const Pattern pattern = Pattern::Parse(a.detection.pattern);
  CameraCalibrationChoices choices = a.choices;
  choices.threads = a.detection.threads;
  const MonoCalibrationOptions o = choices.ToOptions();
  const auto detections = DetectAll(a.detection, pattern);
  const auto found = std::count_if(detections.begin(), detections.end(), [](const Detection& d) { return d.found; });
  Info("calibrating from " + std::to_string(found) + " views (" + std::to_string(detections.size() - found) +
       " images without the target)");
  const CameraCalibrationRun run = CalibrateCameraFromDetections(pattern, detections, o);
  const MonoCalibrationResult& r = run.result;
  const ImageCoverage& coverage = run.coverage;
  nlohmann::json j = CameraCalibrationJson(run);
  AddCameraReportData(r, run.views, o, maps, &j);
  // Outputs are written only once everything succeeded, together.
  outputs.Write(a.output, CameraCalibrationToOpenCVYaml(r, pattern));
  if (!a.ros_output.empty()) outputs.Write(a.ros_output, CameraToRosCameraInfoYaml(r.camera, "camera"));
  // The JSON is built, and checked, before any file is committed.
  const std::string json_text = a.json ? FiniteJsonText(j) : std::string();
  if (!a.report.empty()) outputs.Write(a.report, ReportHtml(j, ReportOptions()));
  outputs.Commit();
  for (const auto& v : r.views)
    if (v.flagged) Info("view " + v.file + " flagged: " + v.flag_reason);
  PrintWarnings(CameraRunWarnings(run));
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
  PrintCoverage(coverage);
  PrintProjectionUncertainty(j.at("projection_uncertainty"), pattern.unit);
  std::printf("written %s\n", a.output.c_str());
}

}  // namespace

void AddCalibrateCamera(CLI::App* calibrate) {
  auto args = std::make_shared<CalibrateCameraArgs>();
  auto* cmd = calibrate->add_subcommand("camera", "intrinsics and distortion of one camera");
  args->detection.Add(cmd);
  cmd->add_option("-o,--output", args->output, "OpenCV YAML camera file to write")->required();
  cmd->add_option("--ros", args->ros_output, "also write a ROS camera_info YAML");
  cmd->add_option("--report", args->report, "also write an HTML report (one self-contained file)");
  cmd->add_flag("--json", args->json, "print the result as one JSON object on stdout");
  cmd->add_flag("--opencv-compatible", args->choices.opencv_compatible,
                "no board bow, no corner rejection: results comparable to cv::calibrateCamera");
  AddCameraModelFlags(cmd, &args->choices);
  cmd->add_option("--uncertainty-distance", args->uncertainty_distances,
                  "also map the projection uncertainty at these distances from the camera (target unit, "
                  "comma-separated); the JSON and report always have the boards' median distance and infinity")
      ->delimiter(',');
  AddStdDevOptions(cmd, &args->choices.std_dev_method, &args->choices.bootstrap_samples, &args->choices.seed);
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
