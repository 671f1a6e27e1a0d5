// flexvi synth camera: rendered target images with their ground truth.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "common.h"
#include "range_validator.h"
#include "flexvi/core/error.h"
#include "flexvi/core/output_set.h"
#include "flexvi/io/camera_yaml.h"
#include "flexvi/synth/render.h"

namespace flexvi::app {

namespace {


struct SynthCameraArgs {
  std::string out_dir;
  std::string pattern = "chessboard:9x7:20";
  std::string camera;  // OpenCV YAML; default: the example camera
  SynthSetOptions options;
};

void Run(const SynthCameraArgs& a) {
  OutputSet outputs;
  outputs.AddFolder(a.out_dir);
  const Camera camera = a.camera.empty() ? ExampleCamera() : ReadOpenCVCamera(a.camera);
  const Pattern pattern = Pattern::Parse(a.pattern);
  Require(a.options.poses.min_visible_fraction == 1 || pattern.HasIds(),
          "--min-visible below 1 needs a board whose corners carry ids (charuco:..., aprilgrid:...): a chessboard cut by the "
          "image border is not detected");
  WriteSyntheticCameraSet(&outputs, a.out_dir, camera, pattern, a.options);
  outputs.Write(a.out_dir + "/true_camera.yaml", CameraToOpenCVYaml(camera));
  outputs.Commit();
  std::printf("rendered %d views into %s (ground_truth.json, true_camera.yaml)\n",
              a.options.num_views, a.out_dir.c_str());
}

}  // namespace

void AddSynthCamera(CLI::App* synth) {
  auto args = std::make_shared<SynthCameraArgs>();
  auto* cmd = synth->add_subcommand("camera", "render target images through a known camera");
  cmd->add_option("--out", args->out_dir, "folder to write")->required();
  cmd->add_option("--pattern", args->pattern, "target")->capture_default_str();
  cmd->add_option("--camera", args->camera, "true camera (OpenCV YAML); default: a 1360x1024 example");
  cmd->add_option("--views", args->options.num_views, "number of images")->check(CLI::Range(1, 10000))->capture_default_str();
  cmd->add_option("--blur", args->options.blur_sigma_px, "Gaussian blur sigma, pixels")->check(InRange(0.0, 20.0))->capture_default_str();
  cmd->add_option("--noise", args->options.noise_sigma, "Gaussian noise sigma, grey levels")->check(InRange(0.0, 100.0))->capture_default_str();
  cmd->add_option("--seed", args->options.seed, "random seed (poses and noise)")
      ->check(SeedNumber())
      ->capture_default_str();
  cmd->add_option("--min-distance", args->options.poses.min_distance, "target unit")->check(InRange(1e-3, 1e6))->capture_default_str();
  cmd->add_option("--max-distance", args->options.poses.max_distance, "target unit")->check(InRange(1e-3, 1e6))->capture_default_str();
  cmd->add_option("--max-tilt", args->options.poses.max_tilt_deg, "degrees, below 80")->check(InRange(0.0, 80.0))->capture_default_str();
  cmd->add_option("--min-visible", args->options.poses.min_visible_fraction,
                  "below 1 (boards with ids: charuco:..., aprilgrid:...): views cut by the image border, at least this "
                  "fraction of the corners inside")
      ->check(InRange(0.05, 1.0))
      ->capture_default_str();
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
