// flexvi rectify: rectified image pairs side by side with horizontal guide lines (a
// visual check that rows correspond), and optionally the rectification maps for video
// (ops/remap_images.h).
#include <memory>

#include "common.h"
#include "flexvi/core/output_set.h"
#include "flexvi/ops/remap_images.h"
#include "option_binding.h"

namespace flexvi::app {

namespace {

struct RectifyArgs {
  ops::RectifyRequest request;
  std::string out_dir;
};

void Run(const RectifyArgs& a) {
  OutputSet outputs;  // every pair or none; the folder appears at the end
  outputs.AddFolder(a.out_dir);
  const auto write = [&](const std::string& name, const std::string& png) {
    outputs.Write(a.out_dir + "/" + name, png);
  };
  const ops::RectifyResult r = ops::Run(a.request, write, DetectionProgress);
  for (const auto& f : r.unmatched) Info("no partner for " + f);
  if (a.request.maps)
    outputs.Write(a.out_dir + "/rectify_maps.yml.gz", ops::RectifyMapsFile(r.maps));
  outputs.Commit();
  std::printf("rectified %zu pairs into %s%s\n", r.images.size(), a.out_dir.c_str(),
              a.request.maps ? " (with rectify_maps.yml.gz)" : "");
}

}  // namespace

void AddRectify(CLI::App* app) {
  auto args = std::make_shared<RectifyArgs>();
  auto* cmd = app->add_subcommand(
      "rectify", "rectified image pairs with guide lines, and rectification maps");
  BindOptions(cmd, &args->request);
  cmd->add_option("--out-dir", args->out_dir, "output folder")->required();
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
