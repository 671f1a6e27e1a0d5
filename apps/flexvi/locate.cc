// flexvi locate: the pose of a target fixed in the cell (a feeder, a fixture) from one
// image and the camera's intrinsics: T_camera_target, its reprojection error, and the
// homography of the target plane (ops/locate.h).
#include "flexvi/ops/locate.h"

#include <Eigen/Core>
#include <iostream>
#include <memory>

#include "common.h"
#include "flexvi/core/finite_check.h"
#include "flexvi/core/output_set.h"
#include "flexvi/ops/locate_json.h"
#include "option_binding.h"

namespace flexvi::app {

namespace {

struct LocateArgs {
  ops::LocateRequest request;
  std::string output;
  bool json = false;
};

void Run(const LocateArgs& a) {
  OutputSet outputs;
  if (!a.output.empty()) outputs.AddFile(a.output);
  const ops::LocateResult r = ops::Run(a.request, DetectionProgress);
  const std::string text = FiniteJsonText(ops::ToJson(r)) + "\n";
  if (!a.output.empty()) outputs.Write(a.output, text);
  outputs.Commit();
  if (a.json) {
    std::cout << text;
    return;
  }
  const Eigen::Matrix4d m = r.location.T_camera_target.Matrix();
  std::printf("T_camera_target (%s), reprojection RMS %.4f px:\n", r.unit.c_str(),
              r.location.rms_px);
  for (int i = 0; i < 4; ++i)
    std::printf("  %12.6f %12.6f %12.6f %12.4f\n", m(i, 0), m(i, 1), m(i, 2), m(i, 3));
}

}  // namespace

void AddLocate(CLI::App* app) {
  auto args = std::make_shared<LocateArgs>();
  auto* cmd = app->add_subcommand("locate", "pose of a fixed target from one image");
  BindOptions(cmd, &args->request);
  cmd->add_option("-o,--output", args->output, "JSON file to write");
  cmd->add_flag("--json", args->json, "one JSON object on stdout");
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
