// flexvi demo: synthesise a set, calibrate it, and print the recovered parameters beside
// the true ones, in units of their reported standard deviations, with what the comparison
// means. The README's main job: it needs no data but what it makes.
#include <filesystem>
#include <memory>

#include "common.h"
#include "flexvi/core/output_set.h"
#include "flexvi/io/camera_yaml.h"
#include "flexvi/synth/render.h"
#include "flexvi/synth/truth_comparison.h"

namespace flexvi::app {

namespace {

struct DemoArgs {
  std::string out_dir = "flexvi-demo";
  SynthSetOptions options;
};

void Run(const DemoArgs& a) {
  OutputSet outputs;
  outputs.AddFolder(a.out_dir);
  const Camera truth = ExampleCamera();
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  Info("rendering " + std::to_string(a.options.num_views) + " synthetic views into " + a.out_dir);
  WriteSyntheticCameraSet(&outputs, a.out_dir + "/images", truth, pattern, a.options);
  // Detected where they are staged: the set appears with its results, or not at all.
  DetectionArgs d;
  d.images = outputs.StagingFolder(a.out_dir) + "/images/*.png";
  d.pattern = pattern.ToString();
  d.request.no_cache = true;
  auto detections = DetectAll(d, pattern);
  for (auto& det : detections)
    det.file = a.out_dir + "/images/" + std::filesystem::path(det.file).filename().string();
  std::vector<std::pair<std::string, std::string>> skipped;
  const auto views = ViewsFromDetections(pattern, detections, &skipped);
  Info("calibrating from " + std::to_string(views.size()) + " views");
  const MonoCalibrationResult r = CalibrateCamera(views, truth.width(), truth.height(), {});
  const TruthComparison c = CompareWithTruth(truth, pattern, a.options, views, r);
  outputs.Write(a.out_dir + "/camera.yaml", CameraCalibrationToOpenCVYaml(r, pattern));
  outputs.Commit();

  std::printf("flexvi demo: %zu synthetic views, blur %.2f px, noise %.1f grey levels\n", views.size(),
              a.options.blur_sigma_px, a.options.noise_sigma);
  std::printf("%-4s %14s %14s %12s %10s %9s   %s\n", "", "true", "recovered", "error", "std dev", "error/sd",
              "on true corners + noise: error/sd");
  for (int i = 0; i < 9; ++i) {
    const double t = truth.params()[i], e = r.camera.params()[i];
    std::printf("%-4s %14.6f %14.6f %12.6f %10.6f %+9.2f   %+9.2f\n", IntrinsicNames()[i], t, e, e - t, r.std_dev[i],
                c.z[i], c.z_on_true_corners[i]);
  }
  std::printf("std dev: as calibrate camera reports it (docs/conventions.md, Errors and uncertainty)\n");
  std::printf("%d of 9 parameters miss the truth by more than 3 std devs (largest: %s, %+.1f); were the std devs "
              "right, 0.3%% of parameters would (0.02 of 9)\n",
              c.beyond_3_sigma, IntrinsicNames()[c.worst], c.z[c.worst]);
  std::printf("the detector's corners are %.4f px RMS off the rendered truth; on the true corners plus independent "
              "noise of that size, %d of 9 miss by more than 3 std devs\n",
              c.detection_rms_px, c.beyond_3_sigma_on_true_corners);
  if (c.beyond_3_sigma > c.beyond_3_sigma_on_true_corners)
    std::printf("meaning: the std devs are right for independent corner noise (the last column: the true corners "
                "plus such noise), so the misses come from the detector's errors on these rendered images, which are "
                "systematic, not independent from corner to corner (a bias of the corner detector), and pull the "
                "distortion terms, which trade off against each other (k1, k2, k3); no std dev computed from the "
                "residuals describes such a bias. The ray difference below is what it costs\n");
  else
    std::printf("meaning: the errors are what the std devs allow\n");
  std::printf("projection difference true vs recovered over the image: mean %.3f px, max %.3f px\n", c.projection_mean_px,
              c.projection_max_px);
  std::printf("rms %.4f px; board bow %.4f %.4f mm (truth: flat)\n", r.rms_px, r.board_warp.x(), r.board_warp.y());
  if (!r.rejected_points.empty()) {
    std::printf("%zu corners rejected (beyond %.0f sigmas of the residuals, at least %.2f px): the detector put them "
                "%.3f to %.3f px from the rendered truth, %.1f to %.1f times its RMS error, where independent noise of "
                "that RMS would put %.2g of the %d corners: the detector's own tail (corners it got wrong), rightly "
                "rejected, not good corners lost\n",
                r.rejected_points.size(), MonoCalibrationOptions().outlier_sigmas,
                MonoCalibrationOptions().outlier_floor_px, c.rejected_min_error_px, c.rejected_max_error_px,
                c.rejected_min_error_px / c.detection_rms_px, c.rejected_max_error_px / c.detection_rms_px,
                c.rejected_expected_by_noise, c.corners);
  } else {
    std::printf("no corner rejected\n");
  }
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
