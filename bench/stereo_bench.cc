// Stereo benchmark on the real captures (../shared/data/stereo-chessboard-9x7):
//  1. speed: 100 pairs, detections cached; ours (both cameras, then the rig) against
//     cv::calibrateCamera x 2 + cv::stereoCalibrate on the same detections;
//  2. accuracy: calibrate on the first 72 pairs as captured, check neighbour distances on
//     the later pairs consistent with the rig, for ours and OpenCV's pipelines.
// Prints Markdown tables for docs/benchmarks.md.
//   --accuracy-only        skip the speed table and OpenCV's accuracy rows
//   --per-pair             every later pair's consistency and errors, and a focal-scale scan
//   --mrcal-corners FILE   write the first --mrcal-pairs N (100) pairs' corners as an mrcal
//                          corners cache (bench/mrcal_stereo.sh, mrcal_stereo_accuracy.sh)
//   detection: --no-symmetric, --symmetric H, --symmetric-fraction F, --subpix H,
//              --subpix-blur SIGMA, --subpix-eps E, --subpix-iterations N, --sector
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <Eigen/Core>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "flexvi/testing/opencv_reference.h"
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
                             double* mono_seconds = nullptr, const StereoCalibrationOptions& options = {}) {
  // Starting cameras only: the joint solve models the bow and rejects corners itself.
  MonoCalibrationOptions mono = MonoCalibrationOptions::OpenCVCompatible();
  mono.compute_std_dev = false;
  const auto t0 = std::chrono::steady_clock::now();
  const Camera l = CalibrateCamera(Side(pairs, true), w, h, mono).camera;
  const Camera r = CalibrateCamera(Side(pairs, false), w, h, mono).camera;
  if (mono_seconds) *mono_seconds = Seconds(t0);
  StereoCalibrationOptions o = options;
  o.mono.compute_std_dev = false;  // the bench times and scores the estimate, not its std devs
  return CalibrateStereo(pairs, l, r, o);
}

// The right corners in the left's numbering: the order with the steadier left-right offset
// (a board numbered from the other end in the right view gives wildly varying offsets).
std::vector<Eigen::Vector2d> RightInLeftOrder(const StereoPairObservations& p) {
  auto spread = [&](const std::vector<Eigen::Vector2d>& rp) {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (size_t i = 0; i < rp.size(); ++i) mean += (p.left_points[i] - rp[i]) / rp.size();
    double s = 0;
    for (size_t i = 0; i < rp.size(); ++i) s += (p.left_points[i] - rp[i] - mean).squaredNorm();
    return s;
  };
  const std::vector<Eigen::Vector2d> rev(p.right_points.rbegin(), p.right_points.rend());
  return spread(rev) < spread(p.right_points) ? rev : p.right_points;
}

}  // namespace

int main(int argc, char** argv) {
  std::string shared = "../shared/data", mrcal_corners;
  bool per_pair = false, accuracy_only = false;
  size_t mrcal_pairs = 100;
  DetectorOptions d;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--per-pair")) per_pair = true;
    if (!std::strcmp(argv[i], "--accuracy-only")) accuracy_only = true;
    if (!std::strcmp(argv[i], "--sector")) d.sector_based = true;
    if (!std::strcmp(argv[i], "--subpix") && i + 1 < argc) d.subpix_half_window = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--mrcal-pairs") && i + 1 < argc) mrcal_pairs = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--no-symmetric")) d.symmetric_refinement = false;
    if (!std::strcmp(argv[i], "--symmetric-fraction") && i + 1 < argc) d.symmetric_window_fraction = std::atof(argv[i + 1]);
    if (!std::strcmp(argv[i], "--symmetric") && i + 1 < argc) d.symmetric_max_half_window = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--subpix-blur") && i + 1 < argc) d.subpix_blur_sigma_px = std::atof(argv[i + 1]);
    if (!std::strcmp(argv[i], "--subpix-eps") && i + 1 < argc) d.subpix_epsilon_px = std::atof(argv[i + 1]);
    if (!std::strcmp(argv[i], "--subpix-iterations") && i + 1 < argc) d.subpix_max_iterations = std::atoi(argv[i + 1]);
  }
  for (int i = 1; i + 1 < argc; ++i) {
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
  d.cache_dir = DefaultCacheDir();
  const auto dl = DetectImageSet(left, pattern, d), dr = DetectImageSet(right, pattern, d);
  std::vector<StereoPairObservations> pairs;
  for (size_t i = 0; i < dl.size(); ++i)
    if (dl[i].found && dr[i].found) pairs.push_back({dl[i].file, dr[i].file, pattern.Points(), dl[i].points, dr[i].points});
  const int w = dl[0].width, h = dl[0].height;

  if (!mrcal_corners.empty()) {
    // The first --mrcal-pairs pairs' corners as an mrcal corners cache, the right views in
    // the left's numbering (mrcal shares each pair's board pose between the cameras).
    std::ofstream out(mrcal_corners);
    out.precision(10);
    out << "# filename x y level\n";
    for (size_t k = 0; k < std::min(mrcal_pairs, pairs.size()); ++k) {
      const auto& p = pairs[k];
      for (const auto* side : {&p.left_file, &p.right_file}) {
        const auto pts = side == &p.left_file ? p.left_points : RightInLeftOrder(p);
        const std::string name = std::filesystem::path(*side).filename().string();
        for (const auto& q : pts) out << name << " " << q.x() << " " << q.y() << " 0\n";
      }
    }
    std::ofstream later(mrcal_corners + ".later-pairs");
    for (size_t k = 72; k < pairs.size(); ++k) later << pairs[k].left_file << "," << pairs[k].right_file << "\n";
  }
  const std::vector<StereoPairObservations> hundred(pairs.begin(), pairs.begin() + std::min<size_t>(100, pairs.size()));
  if (!accuracy_only) {
  std::printf("| %zu pairs, detections cached | seconds | RMS px | pairs used |\n|---|---|---|---|\n", hundred.size());
  auto t0 = std::chrono::steady_clock::now();
  double mono_seconds = 0;
  const auto ours = Ours(hundred, w, h, &mono_seconds);
  std::printf("| ours: starting cameras (%.3f s), then the rig with pair rejection | %.3f | %.4f | %d |\n",
              mono_seconds, Seconds(t0), ours.rms_px, ours.pairs_used);
  t0 = std::chrono::steady_clock::now();
  const auto cv_fixed = OpenCVPipeline(hundred, w, h, false);
  std::printf("| OpenCV: calibrateCamera x 2, stereoCalibrate (FIX_INTRINSIC), all pairs | %.3f | %.4f | %zu |\n", Seconds(t0), cv_fixed.rms, hundred.size());
  }

  const std::vector<StereoPairObservations> calib(pairs.begin(), pairs.begin() + 72), test(pairs.begin() + 72, pairs.end());
  std::printf("\n| calibrated on the first 72 pairs as captured | test pairs checked | distances | bias mm | std mm | MAE mm | max mm |\n|---|---|---|---|---|---|---|\n");
  const auto ours72 = Ours(calib, w, h);
  auto row = [&](const char* name, const StereoRig& rig) {
    const auto c = CheckNeighbourDistances(rig, pattern, test);
    std::printf("| %s | %d | %d | %+.4f | %.4f | %.4f | %.4f |\n", name, c.pairs_checked, c.distances, c.mean_error,
                c.std_error, c.mean_abs_error, c.max_abs_error);
  };
  const StereoRig ours_rig{ours72.left, ours72.right, ours72.T_right_left};
  row("ours (default: symmetric corners, metric depth)", ours_rig);
  StereoCalibrationOptions no_metric;
  no_metric.metric_focal_scale = false;
  const auto plain = Ours(calib, w, h, nullptr, no_metric);
  row("ours without the metric depth step (--no-metric-scale)", {plain.left, plain.right, plain.T_right_left});
  if (per_pair) {
    // Every later pair under our rig: how consistent it is, its own distance errors, and
    // the bias its two views predict (PairDistanceCheck).
    std::printf("\n| test pair | rigid RMS px | epipolar RMS px | depth mm | tilt deg | cameras disagree along the baseline mm | predicted bias mm | bias mm | MAE mm |\n"
                "|---|---|---|---|---|---|---|---|---|\n");
    double within = 0, count = 0;
    for (const auto& p : test) {
      const auto c = CheckNeighbourDistances(ours_rig, pattern, {p}, 1e9);
      Rigid3 pose;
      const auto right = RightInLeftOrder(p);
      const double fit = RigidPairRms(ours_rig.left, ours_rig.right, ours_rig.T_right_left, p.object_points,
                                      p.left_points, right, &pose);
      const double epi = EpipolarRms(ours_rig.left, ours_rig.right, ours_rig.T_right_left, p.left_points, right);
      const PairDistanceCheck& pc = c.pairs.front();
      const Eigen::Vector3d normal = pose.RotationMatrix().col(2);
      std::printf("| %s | %.3f | %.3f | %.0f | %.0f | %+.3f | %+.4f | %+.4f | %.4f |\n",
                  std::filesystem::path(p.left_file).filename().c_str(), fit, epi, pose.translation().z(),
                  std::acos(std::abs(normal.z())) * 180 / M_PI, pc.cameras_disagree_along_baseline, pc.predicted_bias,
                  c.mean_error, c.mean_abs_error);
      if (fit <= 1.0)
        for (double e : c.errors) { within += std::abs(e - c.mean_error); ++count; }
    }
    std::printf("\nconsistent test pairs' MAE with each pair's own bias removed: %.4f mm\n", within / count);
    // The focal-length scale against the reprojection RMS and the held-out check: the RMS
    // hardly changes while the triangulated depth does.
    std::printf("\n| focal scale | RMS px | calibration pairs bias mm | test bias mm | test MAE mm |\n|---|---|---|---|---|\n");
    // Scaled from the solution without the metric step, the rest re-solved.
    StereoCalibrationOptions so = no_metric;
    so.mono.fix_focal_length = true;
    for (double kappa : {-0.005, 0.0, 0.0025, 0.005, 0.0075, 0.01}) {
      Camera l = plain.left, r = plain.right;
      for (Camera* cam : {&l, &r}) { cam->mutable_params()[0] *= 1 + kappa; cam->mutable_params()[1] *= 1 + kappa; }
      const auto res = CalibrateStereo(calib, l, r, so);
      const StereoRig rg{res.left, res.right, res.T_right_left};
      std::vector<StereoPairObservations> used;
      for (size_t i = 0; i < calib.size(); ++i) if (res.pairs[i].used) used.push_back(calib[i]);
      const auto self = CheckNeighbourDistances(rg, pattern, used), c = CheckNeighbourDistances(rg, pattern, test);
      std::printf("| %.4f | %.4f | %+.4f | %+.4f | %.4f |\n", 1 + kappa, res.rms_px, self.mean_error, c.mean_error, c.mean_abs_error);
    }
  }
  if (accuracy_only) return 0;
  row("OpenCV: per-camera intrinsics, stereoCalibrate FIX_INTRINSIC", OpenCVPipeline(calib, w, h, false).rig);
  row("OpenCV: stereoCalibrate refining the intrinsics", OpenCVPipeline(calib, w, h, true).rig);
  // The same OpenCV pipeline on the pairs our rig kept (a hand-clean stand-in).
  std::vector<StereoPairObservations> kept;
  for (size_t i = 0; i < calib.size(); ++i) if (ours72.pairs[i].used) kept.push_back(calib[i]);
  row("OpenCV FIX_INTRINSIC on the pairs ours kept", OpenCVPipeline(kept, w, h, false).rig);

  return 0;
}
