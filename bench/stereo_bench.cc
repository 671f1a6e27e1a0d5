// Stereo benchmark on the real captures (../shared/data/stereo-chessboard-9x7):
//  1. speed: 100 pairs, detections cached; ours (both cameras, then the rig) against
//     cv::calibrateCamera x 2 + cv::stereoCalibrate on the same detections;
//  2. accuracy: calibrate on the first 72 pairs as captured, check neighbour distances on
//     the later pairs consistent with the rig, for ours and OpenCV's pipelines.
// Prints Markdown tables for docs/benchmarks.md. --mrcal-corners FILE writes the first
// 100 pairs' corners as an mrcal corners cache (bench/mrcal_stereo.sh times mrcal on it).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include <Eigen/Core>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "flexvi/calib/opencv_reference.h"
#include "flexvi/calib/stereo_geometry.h"
#include "flexvi/core/files.h"
#include "flexvi/core/parallel.h"
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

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

Rigid3 PnP(const Camera& camera, const std::vector<Eigen::Vector3d>& obj, const std::vector<Eigen::Vector2d>& img) {
  std::vector<cv::Point3d> o;
  std::vector<cv::Point2d> u;
  for (size_t i = 0; i < obj.size(); ++i) {
    o.emplace_back(obj[i].x(), obj[i].y(), obj[i].z());
    u.emplace_back(img[i].x(), img[i].y());
  }
  cv::Mat k;
  cv::eigen2cv(Eigen::Matrix3d(camera.CameraMatrix()), k);
  cv::Vec3d rvec, tvec;
  std::vector<cv::Point3d> flat = o;
  for (auto& q : flat) q.z = 0;
  cv::solvePnP(flat, u, k, camera.Distortion(), rvec, tvec, false, cv::SOLVEPNP_IPPE);
  cv::solvePnP(o, u, k, camera.Distortion(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
  return Rigid3::FromAxisAngle(Eigen::Vector3d(rvec[0], rvec[1], rvec[2]), Eigen::Vector3d(tvec[0], tvec[1], tvec[2]));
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
  row("ours (default)", ours_rig);
  if (per_pair) {
    // Every later pair under our rig: how consistent it is, and its own distance errors.
    std::printf("\n| test pair | rigid RMS px | epipolar RMS px | depth mm | tilt deg | bias mm | MAE mm | MAE from noise mm |\n|---|---|---|---|---|---|---|---|\n");
    for (const auto& p : test) {
      const auto c = CheckNeighbourDistances(ours_rig, pattern, {p}, 1e9);
      Rigid3 pose;
      const double fit = RigidPairRms(ours_rig.left, ours_rig.right, ours_rig.T_right_left, p.object_points,
                                      p.left_points, p.right_points, &pose);
      const double epi = EpipolarRms(ours_rig.left, ours_rig.right, ours_rig.T_right_left, p.left_points, p.right_points);
      // The MAE that corner noise alone would give: the fitted board re-projected, with
      // Gaussian noise of the pair's own rigid-fit level, triangulated.
      std::mt19937 rng(7);
      std::normal_distribution<double> noise(0, fit / std::sqrt(2.0));
      StereoPairObservations sim = p;
      double sim_mae = 0;
      for (int trial = 0; trial < 20; ++trial) {
        for (size_t i = 0; i < p.object_points.size(); ++i) {
          const Eigen::Vector3d x = pose * p.object_points[i];
          sim.left_points[i] = ours_rig.left.Project(x) + Eigen::Vector2d(noise(rng), noise(rng));
          sim.right_points[i] = ours_rig.right.Project(ours_rig.T_right_left * x) + Eigen::Vector2d(noise(rng), noise(rng));
        }
        sim_mae += CheckNeighbourDistances(ours_rig, pattern, {sim}, 1e9).mean_abs_error / 20;
      }
      const Eigen::Vector3d normal = pose.RotationMatrix().col(2);
      std::printf("| %s | %.3f | %.3f | %.0f | %.0f | %+.4f | %.4f | %.4f |\n", std::filesystem::path(p.left_file).filename().c_str(),
                  fit, epi, pose.translation().z(), std::acos(std::abs(normal.z())) * 180 / M_PI, c.mean_error, c.mean_abs_error, sim_mae);
    }
    // Each camera's own board pose (bowed board), compared through the rig.
    std::printf("\n| pair | delta x | delta y | delta z mm | predicted bias | measured bias |\n");
    double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
    for (const auto& q : pattern.Points()) { xmin = std::min(xmin, q.x()); xmax = std::max(xmax, q.x()); ymin = std::min(ymin, q.y()); ymax = std::max(ymax, q.y()); }
    auto bowed = [&](std::vector<Eigen::Vector3d> pts) {
      for (auto& q : pts) {
        const double xn = 2 * (q.x() - xmin) / (xmax - xmin) - 1, yn = 2 * (q.y() - ymin) / (ymax - ymin) - 1;
        q.z() += ours72.board_warp[0] * (1 - xn * xn) + ours72.board_warp[1] * (1 - yn * yn);
      }
      return pts;
    };
    std::vector<StereoPairObservations> all_pairs = calib;
    all_pairs.insert(all_pairs.end(), test.begin(), test.end());
    for (const auto& p : all_pairs) {
      const auto c = CheckNeighbourDistances(ours_rig, pattern, {p}, 1.0);
      if (c.pairs_checked == 0) continue;
      std::vector<Eigen::Vector2d> right = p.right_points;
      const std::vector<Eigen::Vector2d> reversed(right.rbegin(), right.rend());
      if (EpipolarRms(ours_rig.left, ours_rig.right, ours_rig.T_right_left, p.left_points, reversed) <
          EpipolarRms(ours_rig.left, ours_rig.right, ours_rig.T_right_left, p.left_points, right)) right = reversed;
      const auto obj = bowed(p.object_points);
      const Rigid3 tl = PnP(ours_rig.left, obj, p.left_points), tr = PnP(ours_rig.right, obj, right);
      const Eigen::Vector3d delta = (ours_rig.T_right_left * tl).translation() - tr.translation();
      const Eigen::Vector3d b = ours_rig.T_right_left.translation();
      std::printf("| %s | %+.3f | %+.3f | %+.3f | %+.4f | %+.4f |\n", std::filesystem::path(p.left_file).filename().c_str(),
                  delta.x(), delta.y(), delta.z(), 20 * delta.dot(b.normalized()) / b.norm(), c.mean_error);
    }
    {
      // The error budget of the test pairs: per-pair bias against the rest.
      double within = 0, n = 0, rows_bias = 0, cols_bias = 0, nr = 0, nc = 0;
      const auto nb = pattern.NeighbourPairs();
      for (const auto& p : all_pairs) {
        const auto c = CheckNeighbourDistances(ours_rig, pattern, {p}, 1.0);
        if (c.pairs_checked == 0) continue;
        {
          double rb = 0, cb = 0, rn = 0, cn = 0;
          for (size_t k = 0; k < c.errors.size(); ++k) {
            const bool along_row = nb[k].second - nb[k].first == 1;
            (along_row ? rb : cb) += c.errors[k];
            (along_row ? rn : cn) += 1;
          }
          Rigid3 pose;
          RigidPairRms(ours_rig.left, ours_rig.right, ours_rig.T_right_left, p.object_points, p.left_points, p.right_points, &pose);
          const Eigen::Matrix3d R = pose.RotationMatrix();
          // Depth slope of the board's x and y axes (z component of each axis direction).
          std::printf("AXES %s %s rows %+.4f cols %+.4f xz %+.3f yz %+.3f\n", std::filesystem::path(p.left_file).filename().c_str(),
                      &p >= &all_pairs[calib.size()] ? "test" : "calib", rb / rn, cb / cn, R(2, 0), R(2, 1));
        }
        if (&p < &all_pairs[calib.size()]) continue;
        for (size_t k = 0; k < c.errors.size(); ++k) {
          const Eigen::Vector2d mid = 0.5 * (p.left_points[nb[k].first] + p.left_points[nb[k].second]);
          std::printf("ERR %s %d %d %.1f %.1f %+.5f\n", std::filesystem::path(p.left_file).filename().c_str(), nb[k].first, nb[k].second, mid.x(), mid.y(), c.errors[k]);
          within += std::abs(c.errors[k] - c.mean_error); ++n;
          const bool along_row = nb[k].second - nb[k].first == 1;
          (along_row ? rows_bias : cols_bias) += c.errors[k];
          (along_row ? nr : nc) += 1;
        }
      }
      std::printf("\nMAE with each pair's bias removed: %.4f; bias along rows %+.4f (%g), along columns %+.4f (%g)\n", within / n, rows_bias / nr, nr, cols_bias / nc, nc);
    }
    for (const Camera* cam : {&ours_rig.left, &ours_rig.right})
      std::printf("camera fx %.3f fy %.3f fy/fx %.6f cx %.2f cy %.2f\n", cam->fx(), cam->fy(), cam->fy() / cam->fx(), cam->params()[2], cam->params()[3]);
    std::printf("board warp %.4f %.4f\n", ours72.board_warp[0], ours72.board_warp[1]);
    {
      // Time-offset hypothesis: each pair's disagreement against the board's velocity
      // (left-camera poses of the neighbouring frame numbers).
      std::map<int, Rigid3> left_pose;
      std::map<int, Eigen::Vector3d> disagreement;
      for (const auto& p : pairs) {
        const int n = std::atoi(std::filesystem::path(p.left_file).stem().string().substr(5).c_str());
        const auto obj = bowed(p.object_points);
        const Rigid3 tl = PnP(ours_rig.left, obj, p.left_points);
        left_pose[n] = tl;
        const Rigid3 tr = PnP(ours_rig.right, obj, RightInLeftOrder(p));
        disagreement[n] = (ours_rig.T_right_left * tl).translation() - tr.translation();
      }
      for (const auto& [n, d] : disagreement) {
        const bool prev = left_pose.count(n - 1), next = left_pose.count(n + 1);
        if (!prev && !next) continue;
        const Eigen::Vector3d v = (next ? left_pose[n + 1].translation() : left_pose[n].translation()) -
                                  (prev ? left_pose[n - 1].translation() : left_pose[n].translation());
        const Eigen::Vector3d vel = ours_rig.T_right_left.RotationMatrix() * v / ((prev ? 1 : 0) + (next ? 1 : 0));
        std::printf("VEL %d %+.4f %+.4f %+.4f %+.3f %+.3f %+.3f\n", n, d.x(), d.y(), d.z(), vel.x(), vel.y(), vel.z());
      }
    }
    std::printf("\nbaseline T = %.3f %.3f %.3f\n", ours_rig.T_right_left.translation().x(), ours_rig.T_right_left.translation().y(), ours_rig.T_right_left.translation().z());
    // Cross pairs: does a left view fit a neighbouring number's right view better?
    for (size_t i = 0; i < pairs.size(); ++i)
      for (size_t j = i >= 2 ? i - 2 : 0; j < std::min(pairs.size(), i + 3); ++j) {
        if (i == j) continue;
        const int ni = std::atoi(std::filesystem::path(pairs[i].left_file).stem().string().substr(5).c_str());
        const int nj = std::atoi(std::filesystem::path(pairs[j].left_file).stem().string().substr(5).c_str());
        if (std::abs(ni - nj) > 2) continue;
        auto try_fit = [&](const std::vector<Eigen::Vector2d>& r) {
          return RigidPairRms(ours_rig.left, ours_rig.right, ours_rig.T_right_left, pairs[i].object_points, pairs[i].left_points, r);
        };
        const std::vector<Eigen::Vector2d> rev(pairs[j].right_points.rbegin(), pairs[j].right_points.rend());
        const double same = std::min(try_fit(pairs[i].right_points), try_fit(std::vector<Eigen::Vector2d>(pairs[i].right_points.rbegin(), pairs[i].right_points.rend())));
        std::printf("left %d right %d: %.3f px (own pair %.3f)\n", ni, nj, std::min(try_fit(pairs[j].right_points), try_fit(rev)), same);
      }
    std::printf("\n| calibration pair | used | rigid RMS px | epipolar RMS px |\n|---|---|---|---|\n");
    for (const auto& r : ours72.pairs)
      std::printf("| %s | %d | %.3f | %.3f |\n", std::filesystem::path(r.left_file).filename().c_str(), r.used,
                  r.rigid_rms_px, r.epipolar_rms_px);
  }
  if (per_pair) {
    // Depth-scale experiment: both cameras' focal lengths scaled, the rest re-solved.
    for (double kappa : {-0.005, 0.0, 0.0025, 0.005, 0.0075, 0.01}) {
      Camera l = ours72.left, r = ours72.right;
      for (Camera* c : {&l, &r}) { c->mutable_params()[0] *= 1 + kappa; c->mutable_params()[1] *= 1 + kappa; }
      StereoCalibrationOptions so;
      so.mono.fix_focal_length = true;
      const auto res = CalibrateStereo(calib, l, r, so);
      const StereoRig rg{res.left, res.right, res.T_right_left};
      const auto c = CheckNeighbourDistances(rg, pattern, test);
      std::vector<StereoPairObservations> used;
      for (size_t i = 0; i < calib.size(); ++i) if (res.pairs[i].used) used.push_back(calib[i]);
      const auto self = CheckNeighbourDistances(rg, pattern, used);
      std::printf("kappa %+.4f: rms %.4f, test bias %+.4f MAE %.4f; calibration pairs bias %+.4f MAE %.4f; baseline %.3f\n",
                  kappa, res.rms_px, c.mean_error, c.mean_abs_error, self.mean_error, self.mean_abs_error, res.T_right_left.translation().norm());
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
