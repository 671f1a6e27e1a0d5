// flexvi calibrate stereo: both cameras and the rig's geometry from image pairs.
#include <algorithm>
#include <iostream>
#include <memory>

#include "common.h"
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
  bool fix_intrinsics = false;
  bool opencv_compatible = false;
  bool rational = false;
  bool no_metric_scale = false;
  bool json = false;
  bool repeatable = false;
  RepeatableStereoOptions repeat;
  std::string std_dev_method = "bootstrap";
  int bootstrap_samples = StdDevOptions().bootstrap_samples;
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
  const Pattern pattern = Pattern::Parse(a.images.detection.pattern);
  for (const auto* f : {&a.ros_left, &a.ros_right})
    if (!f->empty()) {
      outputs.AddFile(*f);
      MetresPerUnit(pattern.unit);  // ROS files are in metres: a unit we cannot convert fails now
    }
  Require(!a.fix_intrinsics || (!a.left_camera.empty() && !a.right_camera.empty()),
          "--fix-intrinsics needs --left-camera and --right-camera (OpenCV YAML files)");
  const DetectedPairs d = DetectStereoPairs(a.images, pattern);
  for (const auto& f : d.unmatched) Info("no partner for " + f);
  Require(d.pairs.size() >= 3, "the target is found in both images of only " + std::to_string(d.pairs.size()) +
                                   " pairs; stereo calibration needs at least 3");
  StereoCalibrationOptions o = a.opencv_compatible ? StereoCalibrationOptions::OpenCVCompatible()
                                                   : StereoCalibrationOptions();
  o.mono.model = a.rational ? DistortionModel::kRational8 : DistortionModel::kOpenCV5;
  o.fix_intrinsics = a.fix_intrinsics;
  if (a.no_metric_scale) o.metric_focal_scale = false;
  o.mono.std_dev_options.method =
      a.std_dev_method == "covariance" ? StdDevMethod::kCovariance : StdDevMethod::kBootstrap;
  o.mono.std_dev_options.bootstrap_samples = a.bootstrap_samples;
  o.mono.std_dev_options.seed = a.repeat.seed;
  o.mono.std_dev_options.threads = a.images.detection.threads;
  Camera left, right;
  if (a.repeatable) {
    Require(!a.fix_intrinsics, "--repeatable chooses the intrinsics itself: drop --fix-intrinsics");
  } else if (a.fix_intrinsics) {
    left = ReadOpenCVCamera(a.left_camera);
    right = ReadOpenCVCamera(a.right_camera);
    RequireCameraFitsImages(left, d.width, d.height, a.left_camera);
    RequireCameraFitsImages(right, d.width, d.height, a.right_camera);
  } else {
    Info("calibrating each camera on " + std::to_string(d.pairs.size()) + " views");
    const StereoStartingCameras start = StartingCamerasForStereo(d.pairs, d.width, d.height, o.mono);
    Info("pairs agreeing on the cameras' relative pose: " + std::to_string(start.pairs_agreeing) + " of " +
         std::to_string(start.pairs_compared));
    left = start.left;
    right = start.right;
  }
  StereoCalibrationResult r;
  if (a.repeatable) {
    RepeatableStereoOptions ro = a.repeat;
    ro.stereo = o;
    Info("repeatability-oriented: the best of " + std::to_string(ro.num_subsets) + " subsets of " +
         std::to_string(ro.subset_size) + " pairs");
    r = CalibrateStereoRepeatable(d.pairs, d.width, d.height, ro).stereo;
  } else {
    Info("calibrating the rig on " + std::to_string(d.pairs.size()) + " pairs");
    r = CalibrateStereo(d.pairs, left, right, o);
  }
  const StereoRectification rect = Rectify({r.left, r.right, r.T_right_left});
  const ImageCoverage left_coverage = MeasureCoverage(StereoSide(d.pairs, true), d.width, d.height);
  const ImageCoverage right_coverage = MeasureCoverage(StereoSide(d.pairs, false), d.width, d.height);
  nlohmann::json pairs = nlohmann::json::array();
  for (const auto& p : r.pairs)
    pairs.push_back({{"left", p.left_file}, {"right", p.right_file}, {"used", p.used},
                     {"left_rms_px", p.left_rms_px}, {"right_rms_px", p.right_rms_px},
                     {"epipolar_rms_px", p.epipolar_rms_px}, {"rigid_rms_px", p.rigid_rms_px},
                     {"right_renumbered", p.right_renumbered}, {"reason", p.reason}});
  nlohmann::json not_found = nlohmann::json::array();
  for (const auto& [f, why] : d.not_found) not_found.push_back({{"file", f}, {"reason", why}});
  nlohmann::json j = {{"rms", r.rms_px},
                      {"image_width", d.width},
                      {"image_height", d.height},
                      {"M1", MatrixJson(r.left.CameraMatrix())},
                      {"D1", r.left.Distortion()},
                      {"M2", MatrixJson(r.right.CameraMatrix())},
                      {"D2", r.right.Distortion()},
                      {"R", MatrixJson(r.T_right_left.RotationMatrix())},
                      {"T", {r.T_right_left.translation().x(), r.T_right_left.translation().y(), r.T_right_left.translation().z()}},
                      {"E", MatrixJson(r.E)},
                      {"F", MatrixJson(r.F)},
                      {"unit", pattern.unit},
                      {"board_warp", {r.board_warp.x(), r.board_warp.y()}},
                      {"pairs_used", r.pairs_used},
                      {"corners_rejected", r.corners_rejected},
                      {"focal_scale", r.focal_scale},
                      {"metric_bias_before", r.metric_computed ? nlohmann::json(r.metric_bias_before) : nlohmann::json()},
                      {"metric_bias_after", r.metric_computed ? nlohmann::json(r.metric_bias_after) : nlohmann::json()},
                      {"metric_note", r.metric_note},
                      {"metric_cross_validation", MetricCrossValidationJson(r.metric_cv)},
                      {"pairs", pairs},
                      {"coverage", {{"left", CoverageJson(left_coverage)}, {"right", CoverageJson(right_coverage)}}},
                      {"unmatched_images", d.unmatched},
                      {"target_not_found", not_found}};
  j.update(StereoStdDevJson(r));
  AddStereoReportData(r, d.pairs, &j);
  // The JSON is built, and checked, before any file is committed.
  const std::string json_text = a.json ? FiniteJsonText(j) : std::string();
  if (!a.report.empty()) outputs.Write(a.report, ReportHtml(j, ReportOptions()));
  outputs.Write(a.output, StereoToOpenCVYaml(r, rect, pattern));
  const StereoRig rig{r.left, r.right, r.T_right_left};
  if (!a.ros_left.empty())
    outputs.Write(a.ros_left, StereoToRosCameraInfoYaml(rig, rect, pattern.unit, true, "left"));
  if (!a.ros_right.empty())
    outputs.Write(a.ros_right, StereoToRosCameraInfoYaml(rig, rect, pattern.unit, false, "right"));
  outputs.Commit();
  for (const auto& p : r.pairs)
    if (!p.used) Info("rejected pair " + p.left_file + " / " + p.right_file + ": " + p.reason);
  for (const auto& w : left_coverage.warnings) Info("warning: left camera: " + w);
  for (const auto& w : right_coverage.warnings) Info("warning: right camera: " + w);
  if (!r.metric_note.empty()) Info(r.metric_note);
  PrintWarnings(r.warnings);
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
  PrintCoverage(left_coverage, "left");
  PrintCoverage(right_coverage, "right");
  PrintStereoFigures(r, pattern.unit);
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
  cmd->add_flag("--fix-intrinsics", args->fix_intrinsics, "keep the intrinsics of --left-camera/--right-camera");
  cmd->add_option("--left-camera", args->left_camera, "left camera file (OpenCV YAML)");
  cmd->add_option("--right-camera", args->right_camera, "right camera file (OpenCV YAML)");
  cmd->add_flag("--opencv-compatible", args->opencv_compatible,
                "no bow, no corner or pair rejection: cv::stereoCalibrate's problem");
  cmd->add_flag("--rational", args->rational, "rational distortion model");
  cmd->add_flag("--no-metric-scale", args->no_metric_scale,
                "keep the reprojection optimum's focal lengths (no metric depth step)");
  cmd->add_flag("--json", args->json, "print the result as one JSON object on stdout");
  cmd->add_option("--report", args->report, "also write an HTML report (one self-contained file)");
  cmd->add_flag("--repeatable", args->repeatable,
                "repeatability-oriented: intrinsics from the best-RMS subset of --subsets random subsets");
  cmd->add_option("--subsets", args->repeat.num_subsets, "with --repeatable: subsets drawn (m)")->capture_default_str();
  cmd->add_option("--subset-size", args->repeat.subset_size, "with --repeatable: pairs per subset (n)")->capture_default_str();
  cmd->add_option("--seed", args->repeat.seed, "random seed of the bootstrap and of --repeatable's subsets")
      ->capture_default_str();
  AddStdDevOptions(cmd, &args->std_dev_method, &args->bootstrap_samples, nullptr);
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
