// Benchmark: the bootstrap std devs of a camera calibration (issue 13: their cost in
// `calibrate camera`), on the first 96 views of camera 1 of ../shared/data (detections from
// the cache, detected once when absent) and on 96 synthetic views. Prints, per set, the
// CPU and wall seconds of the calibration without std devs, with the covariance's and with
// the bootstrap's, and the bootstrap std devs of fx fy cx cy k1 k2 p1 p2 k3.
//
//   build/bin/bootstrap_bench [--shared ../shared/data] [--samples 100] [--threads 0]
//                             [--solver gauss-newton|ceres] [--radius R]
// `--solver ceres --radius 1e4` is the implementation before 2026-12-15 (Ceres from its
// default trust region); `--solver ceres` alone Ceres from the wide radius.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <string>

#include "flexvi/calib/mono_calibration.h"
#include "flexvi/core/files.h"
#include "flexvi/synth/projected_views.h"

using namespace flexvi;

namespace {

struct Times {
  double wall = 0, cpu = 0;
};

Times Run(const std::vector<ViewObservations>& views, int w, int h, const MonoCalibrationOptions& o,
          MonoCalibrationResult* r) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  *r = CalibrateCamera(views, w, h, o);
  return {std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
          static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC};
}

ResampleSolverKind g_solver = ResampleSolverKind::kGaussNewton;
double g_radius = 1e8;

void Set(const std::string& label, const std::vector<ViewObservations>& views, int w, int h, int samples,
         int threads) {
  MonoCalibrationOptions o;
  o.std_dev_options.resample_solver = g_solver;
  o.std_dev_options.resample_trust_region_radius = g_radius;
  o.std_dev_options.bootstrap_samples = samples;
  o.std_dev_options.threads = threads;
  MonoCalibrationResult r;
  o.compute_std_dev = false;
  const Times none = Run(views, w, h, o, &r);
  o.compute_std_dev = true;
  o.std_dev_options.method = StdDevMethod::kCovariance;
  const Times cov = Run(views, w, h, o, &r);
  o.std_dev_options.method = StdDevMethod::kBootstrap;
  const Times boot = Run(views, w, h, o, &r);
  std::printf("| %s | %zu | %.3f / %.3f | %.3f / %.3f | %.3f / %.3f | %.3f / %.3f |", label.c_str(), views.size(),
              none.cpu, none.wall, cov.cpu, cov.wall, boot.cpu, boot.wall, boot.cpu - cov.cpu,
              boot.wall - cov.wall);
  for (int i = 0; i < 9; ++i) std::printf(" %.4g", r.std_dev[i]);
  std::printf(" |\n");
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  std::string shared = "../shared/data";
  int samples = 100, threads = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--shared")) shared = argv[i + 1];
    if (!std::strcmp(argv[i], "--samples")) samples = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--solver"))
      g_solver = std::strcmp(argv[i + 1], "ceres") ? ResampleSolverKind::kGaussNewton : ResampleSolverKind::kCeres;
    if (!std::strcmp(argv[i], "--radius")) g_radius = std::atof(argv[i + 1]);
  }
  std::printf("resamples solved by %s%s\n", g_solver == ResampleSolverKind::kCeres ? "Ceres" : "Gauss-Newton",
              g_solver == ResampleSolverKind::kCeres ? (", initial trust region " + std::to_string(g_radius)).c_str() : "");
  std::printf("| set | views | no std dev: cpu / wall s | covariance | bootstrap (%d resamples, %d threads) | bootstrap's own | bootstrap std dev fx fy cx cy k1 k2 p1 p2 k3 |\n",
              samples, threads);
  std::printf("|---|---|---|---|---|---|---|\n");
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  const std::string dir = shared + "/stereo-chessboard-9x7";
  if (std::filesystem::exists(dir)) {
    DetectorOptions d;
    d.cache_dir = DefaultCacheDir();
    auto files = ExpandImageSet(dir + "/cam1_*.jpg");
    std::sort(files.begin(), files.end());
    files.resize(std::min<size_t>(files.size(), 96));
    const auto detections = DetectImageSet(files, pattern, d);
    Set("real cam1, first 96 images", ViewsFromDetections(pattern, detections), detections[0].width,
        detections[0].height, samples, threads);
  } else {
    std::printf("(no %s: the real set is skipped)\n", dir.c_str());
  }
  const Camera truth = ExampleCamera();
  Set("synthetic (0.2 px noise)", ProjectedViews(truth, pattern, 96, 0.2, 1), truth.width(), truth.height(), samples,
      threads);
  return 0;
}
