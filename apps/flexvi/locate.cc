// flexvi locate: the pose of a target fixed in the cell (a feeder, a fixture) from one
// image and the camera's intrinsics: T_camera_target, its reprojection error, and the
// homography of the target plane.
#include <iostream>
#include <memory>

#include <Eigen/Core>

#include "common.h"
#include "flexvi/core/finite_check.h"
#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/output_set.h"
#include "flexvi/core/text.h"
#include "flexvi/io/camera_yaml.h"
#include "flexvi/calib/locate.h"

namespace flexvi::app {

namespace {

struct LocateArgs {
  std::string camera;
  DetectionArgs detection;
  std::string output;
  bool json = false;
};

void Run(const LocateArgs& a) {
  OutputSet outputs;
  if (!a.output.empty()) outputs.AddFile(a.output);
  const Camera camera = ReadOpenCVCamera(a.camera);
  const Pattern pattern = Pattern::Parse(a.detection.pattern);
  const auto detections = DetectAll(a.detection, pattern);
  Require(detections.size() == 1, "give one image (the glob matches " + std::to_string(detections.size()) + ")");
  TargetLocation loc;
  try {
    loc = LocateTarget(camera, pattern, detections[0]);
  } catch (const Error& e) {
    throw Error("cannot locate the target in " + Quote(detections[0].file) + " with camera file " + Quote(a.camera) +
                ": " + e.what());
  }
  const Rigid3& T = loc.T_camera_target;
  const double rms = loc.rms_px;
  const Eigen::Matrix3d& he = loc.homography_target_to_undistorted_px;
  const Detection& d = detections[0];
  const Eigen::Vector4d q = T.QuaternionXyzw();
  nlohmann::json j = {{"T_camera_target", MatrixJson(T.Matrix())},
                      {"translation", {T.translation().x(), T.translation().y(), T.translation().z()}},
                      {"quaternion_xyzw", {q[0], q[1], q[2], q[3]}},
                      {"unit", pattern.unit},
                      {"rms_px", rms},
                      {"homography_target_to_undistorted_px", MatrixJson(he)},
                      {"image", d.file}};
  const std::string text = FiniteJsonText(j) + "\n";
  if (!a.output.empty()) outputs.Write(a.output, text);
  outputs.Commit();
  if (a.json) {
    std::cout << FiniteJsonText(j) << "\n";
    return;
  }
  const Eigen::Matrix4d m = T.Matrix();
  std::printf("T_camera_target (%s), reprojection RMS %.4f px:\n", pattern.unit.c_str(), rms);
  for (int i = 0; i < 4; ++i) std::printf("  %12.6f %12.6f %12.6f %12.4f\n", m(i, 0), m(i, 1), m(i, 2), m(i, 3));
}

}  // namespace

void AddLocate(CLI::App* app) {
  auto args = std::make_shared<LocateArgs>();
  auto* cmd = app->add_subcommand("locate", "pose of a fixed target from one image");
  cmd->add_option("--camera", args->camera, "OpenCV YAML camera file")->required();
  args->detection.Add(cmd);
  cmd->add_option("-o,--output", args->output, "JSON file to write");
  cmd->add_flag("--json", args->json, "one JSON object on stdout");
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
