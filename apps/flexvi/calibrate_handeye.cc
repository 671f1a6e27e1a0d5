// flexvi calibrate handeye: the camera-robot transform from matched poses (or from images
// of a target and the robot's poses), with the diagnostics of how well it fits.
#include <iostream>
#include <memory>

#include <Eigen/Core>

#include "common.h"
#include "range_validator.h"
#include "flexvi/report/report.h"
#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/finite_check.h"
#include "flexvi/core/output_set.h"
#include "flexvi/handeye/calibrate_handeye.h"
#include "flexvi/io/camera_yaml.h"
#include "flexvi/io/handeye_yaml.h"
#include "flexvi/pipeline/handeye_calibration.h"

namespace flexvi::app {

namespace {

struct HandEyeArgs {
  std::string poses;
  DetectionArgs detection;  // image input
  std::string camera;
  std::string robot_poses;
  std::string method = "refined";
  std::string pairs = "all";
  std::string setup = "eye-in-hand";
  std::string output;
  std::string report;
  bool json = false;
  bool allow_degenerate = false;
  std::string outliers = "none";  // none | precision
  int bootstrap = 200;
  uint64_t seed = 1;
};

// Camera poses from images (PnP with the camera's intrinsics), paired with the robot poses.
HandEyeImagePoses PosesFromImages(const HandEyeArgs& a) {
  Require(!a.camera.empty() && !a.robot_poses.empty(),
          "image input needs --camera (intrinsics) and --robot-poses (JSON with T_base_flange)");
  const Camera camera = ReadOpenCVCamera(a.camera);
  const Pattern pattern = Pattern::Parse(a.detection.pattern);
  std::string unit;
  const auto robot = LoadRobotPoses(a.robot_poses, &unit);
  const auto detections = DetectAll(a.detection, pattern);
  HandEyeImagePoses out = CameraPosesFromImages(camera, pattern, detections, robot, unit, a.detection.images, a.camera);
  for (const auto& f : out.left_out) Info(f + "; its robot pose is left out");
  return out;
}

std::string StdDevText(const HandEyeStdDev& s) {
  if (!s.available) return "absent: " + s.reason;
  char buf[256];
  std::snprintf(buf, sizeof(buf), "translation %.4g %.4g %.4g, rotation %.4g %.4g %.4g deg", s.translation.x(),
                s.translation.y(), s.translation.z(), s.rotation_deg.x(), s.rotation_deg.y(), s.rotation_deg.z());
  return buf;
}

std::string StdDevFrame(const HandEyeResult& r) {
  return "rotation: X = Exp(d) X_hat, d about the " + r.x_parent + " frame's axes, degrees; translation along the " +
         r.x_parent + " frame's axes, " + r.unit;
}

void Run(const HandEyeArgs& a) {
  OutputSet outputs;
  outputs.AddFile(a.output);
  if (!a.report.empty()) outputs.AddFile(a.report);
  HandEyeCalibrationOptions options;
  HandEyeOptions& o = options.handeye;
  o.method = ParseHandEyeMethod(a.method);
  o.pairs = a.pairs == "all" ? PairMode::kAll : PairMode::kConsecutive;
  o.setup = a.setup == "eye-in-hand" ? HandEyeSetup::kEyeInHand : HandEyeSetup::kEyeToHand;
  o.allow_degenerate = a.allow_degenerate;
  o.bootstrap_samples = a.bootstrap;
  o.seed = a.seed;
  options.outliers = a.outliers == "precision" ? HandEyeOutliers::kPrecision : HandEyeOutliers::kNone;
  Require(a.poses.empty() != a.detection.images.empty(),
          "give either --poses FILE or --images GLOB with --camera and --robot-poses");
  HandEyeImagePoses from_images;
  if (a.poses.empty()) from_images = PosesFromImages(a);
  const PoseSet poses = a.poses.empty() ? from_images.poses : LoadPoseSet(a.poses);
  const HandEyeCalibration c = RunHandEyeCalibration(poses, options, a.poses.empty() ? &from_images : nullptr);
  const HandEyeResult& r = c.result;
  const HandEyeOutlierSelection& elim = c.elimination;
  for (const auto& n : c.notes) Info(n);
  PrintWarnings(HandEyeWarnings(c));
  outputs.Write(a.output, HandEyeToYaml(c));
  nlohmann::json j = HandEyeJson(c);
  AddHandEyeReportData(poses.T_base_flange, &j);
  // The JSON is built, and checked, before any file is committed.
  const std::string json_text = a.json ? FiniteJsonText(j) : std::string();
  if (!a.report.empty()) outputs.Write(a.report, ReportHtml(j, ReportOptions()));
  outputs.Commit();
  if (a.json) {
    std::cout << json_text << "\n";
    return;
  }
  const Eigen::Matrix4d m = r.X.Matrix();
  if (elim.done) {
    std::string list;
    for (int i : elim.poses) list += (list.empty() ? "" : " ") + std::to_string(i);
    std::printf("%s (%s, outlier elimination at threshold %.4g %s: %zu of %zu movements kept, over %zu of %zu poses: %s; "
                "method %s):\n",
                r.x_name.c_str(), r.unit.c_str(), elim.threshold, r.unit.c_str(), elim.movements.size(),
                r.movements.size(), elim.poses.size(), poses.T_base_flange.size(), list.c_str(), elim.solver.c_str());
    std::string pairs;
    for (const auto& [i, j] : elim.movements) pairs += " " + std::to_string(i) + "-" + std::to_string(j);
    std::printf("movements kept:%s\n", pairs.c_str());
  } else {
    std::printf("%s (%s, %zu poses, %zu movements, method %s):\n", r.x_name.c_str(), r.unit.c_str(),
                poses.T_base_flange.size(), r.movements.size(), HandEyeMethodName(o.method).c_str());
  }
  for (int i = 0; i < 4; ++i) std::printf("  %12.6f %12.6f %12.6f %12.4f\n", m(i, 0), m(i, 1), m(i, 2), m(i, 3));
  std::printf("%s translation variance %.4f %.4f %.4f, sum %.4f %s^2; rotation spread %.4f deg\n",
              r.fixed_name.c_str(), r.translation_variance.x(), r.translation_variance.y(),
              r.translation_variance.z(), r.translation_variance_sum, r.unit.c_str(), r.rotation_spread_deg);
  if (elim.done)
    std::printf("Var_sum over all %zu poses: %.4f %s^2 before elimination, %.4f after\n", poses.T_base_flange.size(),
                elim.var_sum_before, r.unit.c_str(), r.translation_variance_sum);
  std::printf("std dev (%s): %s\n", r.std_dev.available ? r.std_dev.method.c_str() : "bootstrap",
              StdDevText(r.std_dev).c_str());
  std::printf("std dev (covariance): %s\n", StdDevText(r.std_dev_covariance).c_str());
  std::printf("  (%s)\n", StdDevFrame(r).c_str());
  std::printf("written %s\n", a.output.c_str());
}

}  // namespace

void AddCalibrateHandEye(CLI::App* calibrate) {
  auto args = std::make_shared<HandEyeArgs>();
  auto* cmd = calibrate->add_subcommand("handeye", "camera-robot transform (AX = XB)");
  cmd->add_option("--poses", args->poses, "pose file: JSON (T_base_flange + T_object_camera or T_camera_target) or CSV");
  args->detection.Add(cmd, false);
  cmd->add_option("--camera", args->camera, "with --images: OpenCV YAML intrinsics");
  cmd->add_option("--robot-poses", args->robot_poses, "with --images: JSON of T_base_flange, one per image (sorted)");
  cmd->add_option("--method", args->method, "refined | park | tsai | horaud | andreff | daniilidis | shah | li")
      ->check(CLI::IsMember({"refined", "park", "tsai", "horaud", "andreff", "daniilidis", "shah", "li"}))
      ->capture_default_str();
  cmd->add_option("--pairs", args->pairs, "movement pairs: all | consecutive")
      ->check(CLI::IsMember({"all", "consecutive"}))->capture_default_str();
  cmd->add_option("--setup", args->setup, "eye-in-hand (X = T_flange_camera) | eye-to-hand (X = T_base_camera)")
      ->check(CLI::IsMember({"eye-in-hand", "eye-to-hand"}))->capture_default_str();
  cmd->add_option("-o,--output", args->output, "YAML file to write")->required();
  cmd->add_flag("--json", args->json, "print the result as one JSON object on stdout");
  cmd->add_option("--report", args->report, "also write an HTML report (one self-contained file)");
  cmd->add_option("--outliers", args->outliers, "none | precision (outlier elimination by precision assessment)")
      ->check(CLI::IsMember({"none", "precision"}))->capture_default_str();
  cmd->add_option("--bootstrap", args->bootstrap, "resamples of the poses for std_dev (0: none)")
      ->check(CLI::Range(0, 100000))->capture_default_str();
  cmd->add_option("--seed", args->seed, "seed of the bootstrap's resampling")->check(SeedNumber())->capture_default_str();
  cmd->add_flag("--allow-degenerate", args->allow_degenerate, "solve degenerate motions anyway (the warning stays in the output)");
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
