// Stereo benchmark on the real captures (../shared/data/stereo-chessboard-9x7):
//  1. speed: 100 pairs, detections cached; ours (both cameras, then the rig) against
//     cv::calibrateCamera x 2 + cv::stereoCalibrate on the same detections;
//  2. accuracy: calibrate on the first 72 pairs as captured, check neighbour distances on
//     the later pairs consistent with the rig, for ours and OpenCV's pipelines.
// Prints Markdown tables for docs/benchmarks.md. --mrcal-corners FILE writes the first
// 100 pairs' corners as an mrcal corners cache (bench/mrcal_stereo.sh times mrcal on it).
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <Eigen/Core>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "flexvi/calib/opencv_reference.h"
#include "flexvi/calib/stereo_geometry.h"
#include "flexvi/core/files.h"

using namespace flexvi;

namespace {

double Seconds(const std::chrono::steady_clock::time_point& t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<ViewObservations> Side(const std::vector<StereoPairObservations>& pairs, bool left) {
  std::vector<ViewObservations> v;
  for (const auto& p : pairs) v.push_back({left ? p.left_file : p.right_file, p.object_points, left ? p.left_points : p.right_points});
  return v;
}

OpenCVStereoCalibration OpenCVPipeline(const std::vector<StereoPairObservations>& pairs, int w, int h, bool refine) {
  return StereoCalibrateWithOpenCV(pairs, w, h, refine);
}

StereoCalibrationResult Ours(const std::vector<StereoPairObservations>& pairs, int w, int h,
                             double* mono_seconds = nullptr) {
  // Starting cameras only: the joint solve models the bow and rejects corners itself.
  const MonoCalibrationOptions mono = MonoCalibrationOptions::OpenCVCompatible();
  const auto t0 = std::chrono::steady_clock::now();
  const Camera l = CalibrateCamera(Side(pairs, true), w, h, mono).camera;
  const Camera r = CalibrateCamera(Side(pairs, false), w, h, mono).camera;
  if (mono_seconds) *mono_seconds = Seconds(t0);
  return CalibrateStereo(pairs, l, r, {});
}

}  // namespace

int main(int argc, char** argv) {
  std::string shared = "../shared/data", mrcal_corners;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--shared")) shared = argv[i + 1];
    if (!std::strcmp(argv[i], "--mrcal-corners")) mrcal_corners = argv[i + 1];
  }
  cv::setNumThreads(1);
  const std::string dir = shared + "/stereo-chessboard-9x7";
  if (!std::filesystem::exists(dir)) {
    std::printf("no %s: nothing to measure\n", dir.c_str());
    return 0;
  }
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  const auto files = PairImagesByNumber(ExpandImageSet(dir + "/cam1_*.jpg"), ExpandImageSet(dir + "/cam2_*.jpg"), nullptr);
  std::vector<std::string> left, right;
  for (const auto& [l, r] : files) { left.push_back(l); right.push_back(r); }
  DetectorOptions d;
  d.cache_dir = DefaultCacheDir();
  const auto dl = DetectImageSet(left, pattern, d), dr = DetectImageSet(right, pattern, d);
  std::vector<StereoPairObservations> pairs;
  for (size_t i = 0; i < dl.size(); ++i)
    if (dl[i].found && dr[i].found) pairs.push_back({dl[i].file, dr[i].file, pattern.Points(), dl[i].points, dr[i].points});
  const int w = dl[0].width, h = dl[0].height;

  const std::vector<StereoPairObservations> hundred(pairs.begin(), pairs.begin() + std::min<size_t>(100, pairs.size()));
  std::printf("| %zu pairs, detections cached | seconds | RMS px | pairs used |\n|---|---|---|---|\n", hundred.size());
  auto t0 = std::chrono::steady_clock::now();
  double mono_seconds = 0;
  const auto ours = Ours(hundred, w, h, &mono_seconds);
  std::printf("| ours: starting cameras (%.3f s), then the rig with pair rejection | %.3f | %.4f | %d |\n",
              mono_seconds, Seconds(t0), ours.rms_px, ours.pairs_used);
  t0 = std::chrono::steady_clock::now();
  const auto cv_fixed = OpenCVPipeline(hundred, w, h, false);
  std::printf("| OpenCV: calibrateCamera x 2, stereoCalibrate (FIX_INTRINSIC), all pairs | %.3f | %.4f | %zu |\n", Seconds(t0), cv_fixed.rms, hundred.size());

  const std::vector<StereoPairObservations> calib(pairs.begin(), pairs.begin() + 72), test(pairs.begin() + 72, pairs.end());
  std::printf("\n| calibrated on the first 72 pairs as captured | test pairs checked | distances | bias mm | std mm | MAE mm | max mm |\n|---|---|---|---|---|---|---|\n");
  const auto ours72 = Ours(calib, w, h);
  auto row = [&](const char* name, const StereoRig& rig) {
    const auto c = CheckNeighbourDistances(rig, pattern, test);
    std::printf("| %s | %d | %d | %+.4f | %.4f | %.4f | %.4f |\n", name, c.pairs_checked, c.distances, c.mean_error,
                c.std_error, c.mean_abs_error, c.max_abs_error);
  };
  const StereoRig ours_rig{ours72.left, ours72.right, ours72.T_right_left};
  row("ours (default)", ours_rig);
  row("OpenCV: per-camera intrinsics, stereoCalibrate FIX_INTRINSIC", OpenCVPipeline(calib, w, h, false).rig);
  row("OpenCV: stereoCalibrate refining the intrinsics", OpenCVPipeline(calib, w, h, true).rig);
  // The same OpenCV pipeline on the pairs our rig kept (a hand-clean stand-in).
  std::vector<StereoPairObservations> kept;
  for (size_t i = 0; i < calib.size(); ++i) if (ours72.pairs[i].used) kept.push_back(calib[i]);
  row("OpenCV FIX_INTRINSIC on the pairs ours kept", OpenCVPipeline(kept, w, h, false).rig);

  if (!mrcal_corners.empty()) {
    std::ofstream out(mrcal_corners);
    out << "# filename x y level\n";
    for (const auto& p : hundred)
      for (const auto* side : {&p.left_file, &p.right_file}) {
        const auto& pts = side == &p.left_file ? p.left_points : p.right_points;
        const std::string name = std::filesystem::path(*side).filename().string();
        for (const auto& q : pts) out << name << " " << q.x() << " " << q.y() << " 0\n";
      }
  }
  return 0;
}
