// flexvi undistort: images without lens distortion, through OpenCV's remap
// (ops/remap_images.h).
#include <memory>

#include "common.h"
#include "flexvi/core/output_set.h"
#include "flexvi/ops/remap_images.h"
#include "option_binding.h"

namespace flexvi::app {

namespace {

struct UndistortArgs {
  ops::UndistortRequest request;
  std::string out_dir;
};

void Run(const UndistortArgs& a) {
  OutputSet outputs;  // every image or none; the folder appears at the end
  outputs.AddFolder(a.out_dir);
  const auto write = [&](const std::string& name, const std::string& png) {
    outputs.Write(a.out_dir + "/" + name, png);
  };
  const ops::UndistortResult r = ops::Run(a.request, write, DetectionProgress);
  outputs.Commit();
  std::printf("undistorted %zu images into %s\n", r.images.size(), a.out_dir.c_str());
}

}  // namespace

void AddUndistort(CLI::App* app) {
  auto args = std::make_shared<UndistortArgs>();
  auto* cmd = app->add_subcommand("undistort", "remove lens distortion from images");
  BindOptions(cmd, &args->request);
  cmd->add_option("--out-dir", args->out_dir, "folder for the undistorted PNGs")
      ->required();
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
