// Benchmark: our camera solver against cv::calibrateCamera on the same detections, at 12,
// 24, 48 and 96 real views (../shared/data) and 264 synthetic views. Prints a Markdown
// table (seconds, RMS) for docs/benchmarks.md. Optionally writes the detections as an
// mrcal corners cache (--mrcal-corners FILE, with the view list it used) so that
// bench/mrcal_compare.sh can time mrcal on exactly the same corners.
//
//   build/bin/calib_bench [--shared ../shared/data] [--threads 2] [--mrcal-corners F]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "flexvi/calib/mono_calibration.h"
#include "flexvi/testing/opencv_reference.h"
#include "flexvi/core/files.h"
#include "flexvi/synth/projected_views.h"

using namespace flexvi;

namespace {

double Seconds(const std::chrono::steady_clock::time_point& t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double OpenCVCalibrate(const std::vector<ViewObservations>& views, int w, int h, double* seconds) {
  const OpenCVCalibration r = CalibrateWithOpenCV(views, w, h, 0);
  *seconds = r.seconds;
  return r.rms;
}

double OursCalibrate(const std::vector<ViewObservations>& views, int w, int h, int threads,
                     int repeats, double* seconds, bool full_model = false) {
  MonoCalibrationOptions o =
      full_model ? MonoCalibrationOptions() : MonoCalibrationOptions::OpenCVCompatible();
  o.threads = threads;
  o.compute_std_dev = false;  // the solve's time; the bootstrap's is measured on its own
  std::vector<double> times;
  double rms = 0;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    rms = CalibrateCamera(views, w, h, o).rms_px;
    times.push_back(Seconds(t0));
  }
  std::sort(times.begin(), times.end());
  *seconds = times[times.size() / 2];
  return rms;
}

void Row(const std::string& label, const std::vector<ViewObservations>& views, int w, int h, int threads) {
  double t_cv = 0, t_ours = 0, t_ours1 = 0, t_full = 0;
  const double rms_cv = OpenCVCalibrate(views, w, h, &t_cv);
  const int repeats = views.size() > 100 ? 3 : 7;
  const double rms_ours = OursCalibrate(views, w, h, threads, repeats, &t_ours);
  OursCalibrate(views, w, h, 1, repeats, &t_ours1);
  const double rms_full = OursCalibrate(views, w, h, 1, repeats, &t_full, true);
  std::printf("| %s | %zu | %.4f | %.8f | %.8f | %.4f | %.4f | %.0fx | %.0fx | %.4f | %.4f |\n",
              label.c_str(), views.size(), t_cv, rms_cv, rms_ours, t_ours1, t_ours, t_cv / t_ours1,
              t_cv / t_ours, t_full, rms_full);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  std::string shared = "../shared/data", mrcal_corners;
  int threads = 2;
  bool real_only = false;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--shared")) shared = argv[i + 1];
    if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--mrcal-corners")) mrcal_corners = argv[i + 1];
    if (!std::strcmp(argv[i], "--real-only")) real_only = std::atoi(argv[i + 1]) != 0;
  }
  cv::setNumThreads(1);
  std::printf("| set | views | OpenCV s | OpenCV RMS | ours RMS | ours s (1 thread) | ours s (%d threads) | speed-up 1 thread | speed-up %d threads | ours s, bow + outliers (1 thread) | its RMS |\n",
              threads, threads);
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  const std::string dir = shared + "/stereo-chessboard-9x7";
  if (std::filesystem::exists(dir)) {
    DetectorOptions d;
    d.cache_dir = DefaultCacheDir();
    const auto detections = DetectImageSet(ExpandImageSet(dir + "/cam1_*.jpg"), pattern, d);
    const auto views = ViewsFromDetections(pattern, detections);
    for (size_t n : {12, 24, 48, 96}) {
      if (views.size() < n) break;
      Row("real cam1", std::vector<ViewObservations>(views.begin(), views.begin() + n),
          detections[0].width, detections[0].height, threads);
    }
    if (!mrcal_corners.empty()) {
      // mrcal's corners cache: "filename x y level" per point, "filename - - -" when none.
      std::ofstream out(mrcal_corners);
      out << "# filename x y level\n";
      for (const auto& det : detections) {
        const std::string name = std::filesystem::path(det.file).filename().string();
        if (!det.found) { out << name << " - - -\n"; continue; }
        for (const auto& p : det.points) out << name << " " << p.x() << " " << p.y() << " 0\n";
      }
    }
  } else {
    std::printf("(no %s: real rows skipped)\n", dir.c_str());
  }
  if (real_only) return 0;
  // 264 synthetic views: exact projections plus 0.2 px noise.
  const Camera truth = ExampleCamera();
  const auto synth = ProjectedViews(truth, pattern, 264, 0.2, 1);
  Row("synthetic", synth, truth.width(), truth.height(), threads);
  return 0;
}
