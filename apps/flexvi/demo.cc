// flexvi demo: synthesise a set, calibrate it, and print the recovered parameters beside
// the true ones. The README's main job: it needs no data but what it makes.
#include <algorithm>
#include <filesystem>
#include <memory>

#include "common.h"
#include "flexvi/core/files.h"
#include "flexvi/io/camera_yaml.h"
#include "flexvi/synth/render.h"

namespace flexvi::app {

namespace {

struct DemoArgs {
  std::string out_dir = "flexvi-demo";
  SynthSetOptions options;
};

void Run(const DemoArgs& a) {
  const Camera truth = ExampleCamera();
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  Info("rendering " + std::to_string(a.options.num_views) + " synthetic views into " + a.out_dir);
  WriteSyntheticCameraSet(a.out_dir + "/images", truth, pattern, a.options);
  DetectionArgs d;
  d.images = a.out_dir + "/images/*.png";
  d.no_cache = true;
  const auto detections = DetectAll(d, pattern);
  std::vector<std::pair<std::string, std::string>> skipped;
  const auto views = ViewsFromDetections(pattern, detections, &skipped);
  Info("calibrating from " + std::to_string(views.size()) + " views");
  const MonoCalibrationResult r = CalibrateCamera(views, truth.width(), truth.height(), {});
  WriteFileAtomically(a.out_dir + "/camera.yaml", CameraCalibrationToOpenCVYaml(r, pattern));
  std::printf("flexvi demo: %zu synthetic views, blur %.2f px, noise %.1f grey levels\n",
              views.size(), a.options.blur_sigma_px, a.options.noise_sigma);
  std::printf("%-4s %14s %14s %12s %10s\n", "", "true", "recovered", "error", "std dev");
  for (int i = 0; i < 9; ++i) {
    const double t = truth.params()[i], e = r.camera.params()[i];
    std::printf("%-4s %14.6f %14.6f %12.6f %10.6f\n", IntrinsicNames()[i], t, e, e - t, r.std_dev[i]);
  }
  // Distortion terms trade off against each other (k2 against k3 above all), so the
  // telling number is how far the two models put the same ray apart, over the image.
  double worst = 0, sum = 0;
  int count = 0;
  for (int y = 0; y < truth.height(); y += 32)
    for (int x = 0; x < truth.width(); x += 32) {
      const Eigen::Vector2d xy = truth.Unproject(Eigen::Vector2d(x, y));
      const double e = (r.camera.Project(Eigen::Vector3d(xy.x(), xy.y(), 1)) - Eigen::Vector2d(x, y)).norm();
      worst = std::max(worst, e);
      sum += e;
      ++count;
    }
  std::printf("projection difference true vs recovered over the image: mean %.3f px, max %.3f px\n",
              sum / count, worst);
  std::printf("rms %.4f px; board bow %.4f %.4f mm (truth: flat); %zu corners rejected\n", r.rms_px,
              r.board_warp.x(), r.board_warp.y(), r.rejected_points.size());
  std::printf("written %s/camera.yaml\n", a.out_dir.c_str());
}

}  // namespace

void AddDemo(CLI::App* app) {
  auto args = std::make_shared<DemoArgs>();
  auto* cmd = app->add_subcommand("demo", "synthesise a set, calibrate it, compare with the truth");
  cmd->add_option("--out", args->out_dir, "folder for the synthetic set and results")->capture_default_str();
  cmd->add_option("--views", args->options.num_views, "number of images")->check(CLI::Range(3, 1000))->capture_default_str();
  cmd->add_option("--seed", args->options.seed, "random seed")->capture_default_str();
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
