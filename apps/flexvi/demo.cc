// flexvi demo: synthesise a set, calibrate it, and print the recovered parameters beside
// the true ones, in units of their reported standard deviations, with what the comparison
// means. The README's main job: it needs no data but what it makes.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <random>

#include "common.h"
#include "flexvi/core/output_set.h"
#include "flexvi/io/camera_yaml.h"
#include "flexvi/synth/render.h"

namespace flexvi::app {

namespace {

struct DemoArgs {
  std::string out_dir = "flexvi-demo";
  SynthSetOptions options;
};

// The rendered truth of every view's corners, in the detector's numbering (a chessboard
// may be numbered from either end).
std::vector<std::vector<Eigen::Vector2d>> TrueCorners(const Camera& truth, const Pattern& pattern,
                                                      const SynthSetOptions& o,
                                                      const std::vector<ViewObservations>& views) {
  const auto poses = RandomTargetPoses(truth, pattern, o.num_views, o.seed, o.poses);
  const TargetRenderer renderer(truth, pattern);
  std::vector<std::vector<Eigen::Vector2d>> out;
  for (const auto& v : views) {
    const std::string name = std::filesystem::path(v.file).filename().string();  // img_007.png
    const size_t index = std::stoul(name.substr(4, 3));
    std::vector<Eigen::Vector2d> t = renderer.TruePoints(poses.at(index));
    double forward = 0, backward = 0;
    for (size_t i = 0; i < t.size(); ++i) {
      forward += (v.image_points[i] - t[i]).norm();
      backward += (v.image_points[i] - t[t.size() - 1 - i]).norm();
    }
    if (backward < forward) std::reverse(t.begin(), t.end());
    out.push_back(t);
  }
  return out;
}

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
  d.no_cache = true;
  auto detections = DetectAll(d, pattern);
  for (auto& det : detections)
    det.file = a.out_dir + "/images/" + std::filesystem::path(det.file).filename().string();
  std::vector<std::pair<std::string, std::string>> skipped;
  const auto views = ViewsFromDetections(pattern, detections, &skipped);
  Info("calibrating from " + std::to_string(views.size()) + " views");
  const MonoCalibrationResult r = CalibrateCamera(views, truth.width(), truth.height(), {});
  outputs.Write(a.out_dir + "/camera.yaml", CameraCalibrationToOpenCVYaml(r, pattern));
  outputs.Commit();

  // The detector's own errors against the rendered truth.
  const auto true_corners = TrueCorners(truth, pattern, a.options, views);
  double sq = 0;
  int count = 0;
  for (size_t v = 0; v < views.size(); ++v)
    for (size_t i = 0; i < views[v].image_points.size(); ++i) {
      sq += (views[v].image_points[i] - true_corners[v][i]).squaredNorm();
      ++count;
    }
  const double detection_rms = std::sqrt(sq / count);
  // The same calibration on the true corners plus independent Gaussian noise of the
  // detector's size: what the standard deviations promise when their assumption holds.
  std::vector<ViewObservations> ideal = views;
  std::mt19937 rng(static_cast<unsigned>(a.options.seed));
  std::normal_distribution<double> noise(0, detection_rms / std::sqrt(2.0));
  for (size_t v = 0; v < ideal.size(); ++v)
    for (size_t i = 0; i < ideal[v].image_points.size(); ++i)
      ideal[v].image_points[i] = true_corners[v][i] + Eigen::Vector2d(noise(rng), noise(rng));
  const MonoCalibrationResult ri = CalibrateCamera(ideal, truth.width(), truth.height(), {});

  std::printf("flexvi demo: %zu synthetic views, blur %.2f px, noise %.1f grey levels\n", views.size(),
              a.options.blur_sigma_px, a.options.noise_sigma);
  std::printf("%-4s %14s %14s %12s %10s %9s   %s\n", "", "true", "recovered", "error", "std dev", "error/sd",
              "on true corners + noise: error/sd");
  int beyond = 0, beyond_ideal = 0;
  double worst_z = 0;
  const char* worst_name = "";
  for (int i = 0; i < 9; ++i) {
    const double t = truth.params()[i], e = r.camera.params()[i];
    const double z = (e - t) / r.std_dev[i], zi = (ri.camera.params()[i] - t) / ri.std_dev[i];
    beyond += std::abs(z) > 3;
    beyond_ideal += std::abs(zi) > 3;
    if (std::abs(z) > std::abs(worst_z)) { worst_z = z; worst_name = IntrinsicNames()[i]; }
    std::printf("%-4s %14.6f %14.6f %12.6f %10.6f %+9.2f   %+9.2f\n", IntrinsicNames()[i], t, e, e - t, r.std_dev[i],
                z, zi);
  }
  std::printf("std dev: as calibrate camera reports it (docs/conventions.md, Errors and uncertainty)\n");
  std::printf("%d of 9 parameters miss the truth by more than 3 std devs (largest: %s, %+.1f); were the std devs "
              "right, 0.3%% of parameters would (0.02 of 9)\n",
              beyond, worst_name, worst_z);
  std::printf("the detector's corners are %.4f px RMS off the rendered truth; on the true corners plus independent "
              "noise of that size, %d of 9 miss by more than 3 std devs\n",
              detection_rms, beyond_ideal);
  if (beyond > beyond_ideal)
    std::printf("meaning: the std devs are right for independent corner noise (the last column: the true corners "
                "plus such noise), so the misses come from the detector's errors on these rendered images, which are "
                "systematic, not independent from corner to corner (a bias of the corner detector), and pull the "
                "distortion terms, which trade off against each other (k1, k2, k3); no std dev computed from the "
                "residuals describes such a bias. The ray difference below is what it costs\n");
  else
    std::printf("meaning: the errors are what the std devs allow\n");
  // Distortion terms trade off against each other (k2 against k3 above all), so the
  // telling number is how far the two models put the same ray apart, over the image.
  double worst = 0, sum = 0;
  int rays = 0;
  for (int y = 0; y < truth.height(); y += 32)
    for (int x = 0; x < truth.width(); x += 32) {
      const Eigen::Vector2d xy = truth.Unproject(Eigen::Vector2d(x, y));
      const double e = (r.camera.Project(Eigen::Vector3d(xy.x(), xy.y(), 1)) - Eigen::Vector2d(x, y)).norm();
      worst = std::max(worst, e);
      sum += e;
      ++rays;
    }
  std::printf("projection difference true vs recovered over the image: mean %.3f px, max %.3f px\n", sum / rays, worst);
  std::printf("rms %.4f px; board bow %.4f %.4f mm (truth: flat)\n", r.rms_px, r.board_warp.x(), r.board_warp.y());
  if (!r.rejected_points.empty()) {
    // Rejected corners against the truth: outliers of the detector, or good corners lost?
    double min_error = 1e300, max_error = 0;
    for (const auto& p : r.rejected_points) {
      const double e = (views[p.view].image_points[p.point] - true_corners[p.view][p.point]).norm();
      min_error = std::min(min_error, e);
      max_error = std::max(max_error, e);
    }
    // Independent Gaussian errors of RMS s (both coordinates) exceed t with probability
    // exp(-t^2 / s^2).
    const double expected = count * std::exp(-min_error * min_error / (detection_rms * detection_rms));
    std::printf("%zu corners rejected (beyond %.0f sigmas of the residuals, at least %.2f px): the detector put them "
                "%.3f to %.3f px from the rendered truth, %.1f to %.1f times its RMS error, where independent noise of "
                "that RMS would put %.2g of the %d corners: the detector's own tail (corners it got wrong), rightly "
                "rejected, not good corners lost\n",
                r.rejected_points.size(), MonoCalibrationOptions().outlier_sigmas,
                MonoCalibrationOptions().outlier_floor_px, min_error, max_error, min_error / detection_rms,
                max_error / detection_rms, expected, count);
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
