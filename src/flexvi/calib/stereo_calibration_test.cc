#include "flexvi/calib/stereo_calibration.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <random>

#include "flexvi/testing/opencv_reference.h"
#include "flexvi/calib/stereo_geometry.h"
#include "flexvi/core/bootstrap.h"
#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/synth/render.h"

namespace flexvi {
namespace {

const Pattern kBoard = Pattern::Parse("chessboard:9x7:20");

struct RealStereoData {
  std::vector<StereoPairObservations> pairs;  // both found, by increasing number
  int width = 0, height = 0;
};

const RealStereoData* LoadReal() {
  static RealStereoData* data = nullptr;
  const std::string dir = std::string(FLEXVI_SHARED_DATA) + "/stereo-chessboard-9x7";
  if (!std::filesystem::exists(dir)) return nullptr;
  if (data) return data;
  data = new RealStereoData;
  const auto matched = PairImagesByNumber(ExpandImageSet(dir + "/cam1_*.jpg"), ExpandImageSet(dir + "/cam2_*.jpg"), nullptr);
  std::vector<std::string> left, right;
  for (const auto& [l, r] : matched) { left.push_back(l); right.push_back(r); }
  const auto dl = DetectImageSet(left, kBoard, DetectorOptions());
  const auto dr = DetectImageSet(right, kBoard, DetectorOptions());
  for (size_t i = 0; i < dl.size(); ++i)
    if (dl[i].found && dr[i].found)
      data->pairs.push_back({dl[i].file, dr[i].file, kBoard.Points(), dl[i].points, dr[i].points});
  data->width = dl[0].width;
  data->height = dl[0].height;
  return data;
}

std::vector<ViewObservations> Views(const std::vector<StereoPairObservations>& pairs, bool left) {
  std::vector<ViewObservations> v;
  for (const auto& p : pairs) v.push_back({left ? p.left_file : p.right_file, p.object_points, left ? p.left_points : p.right_points});
  return v;
}

// Calibrate on the first 72 pairs as captured (the inconsistent ones included), check on
// the later pairs that are consistent: neighbouring corners must triangulate 20.0 mm
// apart. The goal: MAE at most 0.045 mm and a bias within 0.005 mm (OpenCV's
// pipeline on such data: 0.067 to 0.072 mm, bias about -0.015 mm;
// ../shared/notes/peer-figures.md). Measured: MAE 0.0404, bias -0.0027 mm.
TEST(StereoRealTest, NeighbourDistancesOnHeldOutPairs) {
  const RealStereoData* data = LoadReal();
  if (!data) GTEST_SKIP() << "no ../shared/data (real images); skipped";
  ASSERT_GE(data->pairs.size(), 100u);
  const std::vector<StereoPairObservations> calib(data->pairs.begin(), data->pairs.begin() + 72);
  const std::vector<StereoPairObservations> test(data->pairs.begin() + 72, data->pairs.end());
  StereoCalibrationOptions o;
  o.mono.compute_std_dev = false;  // StdDevPredictsDisjointHalves checks them
  const auto left = CalibrateCamera(Views(calib, true), data->width, data->height, o.mono);
  const auto right = CalibrateCamera(Views(calib, false), data->width, data->height, o.mono);
  const auto r = CalibrateStereo(calib, left.camera, right.camera, o);
  int rejected = 0;
  for (const auto& p : r.pairs) rejected += !p.used;
  std::printf("stereo: rms %.4f px, %d of %zu pairs used, %d corners rejected, baseline %.3f mm, bow %.3f %.3f\n",
              r.rms_px, r.pairs_used, calib.size(), r.corners_rejected, r.T_right_left.translation().norm(),
              r.board_warp.x(), r.board_warp.y());
  const auto check = CheckNeighbourDistances({r.left, r.right, r.T_right_left}, kBoard, test);
  std::printf("check: %d pairs (%zu skipped), %d distances, bias %.4f mm, std %.4f, MAE %.4f, max %.4f\n",
              check.pairs_checked, check.pairs_skipped.size(), check.distances, check.mean_error,
              check.std_error, check.mean_abs_error, check.max_abs_error);
  EXPECT_GT(rejected, 5);  // about a third of these captures are not simultaneous
  EXPECT_GE(check.pairs_checked, 25);
  EXPECT_LE(check.mean_abs_error, 0.045);
  EXPECT_LE(std::abs(check.mean_error), 0.005);
}

}  // namespace
}  // namespace flexvi

namespace flexvi {
namespace {

// Exact projections through a known rig triangulate to exact distances, and the solver
// recovers the rig; a pair whose board moved between exposures is rejected.
TEST(StereoSyntheticTest, RecoversRigAndRejectsMovedPairs) {
  const Camera left = ExampleCamera();
  Camera right = ExampleCamera();
  right.mutable_params()[0] = 2610;
  right.mutable_params()[2] = 700;
  const Rigid3 T_right_left = Rigid3::FromAxisAngle(Eigen::Vector3d(0.01, -0.08, 0.005), Eigen::Vector3d(-120, 2, 5));
  std::mt19937 rng(9);
  std::normal_distribution<double> noise(0, 0.1);
  std::vector<StereoPairObservations> pairs;
  PoseSamplingOptions po;
  po.min_distance = 600;
  const auto poses = RandomTargetPoses(left, kBoard, 30, 8, po);
  for (size_t i = 0; i < poses.size(); ++i) {
    StereoPairObservations p{"l" + std::to_string(i), "r" + std::to_string(i), kBoard.Points(), {}, {}};
    // Pairs 3 and 7: the board moved 4 mm along the baseline between the exposures.
    const Rigid3 moved = (i == 3 || i == 7) ? Rigid3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(4, 0, 0)) * poses[i] : poses[i];
    for (const auto& x : p.object_points) {
      p.left_points.push_back(left.Project(poses[i] * x) + Eigen::Vector2d(noise(rng), noise(rng)));
      p.right_points.push_back(right.Project(T_right_left * (moved * x)) + Eigen::Vector2d(noise(rng), noise(rng)));
    }
    pairs.push_back(p);
  }
  StereoCalibrationOptions o;
  const auto r = CalibrateStereo(pairs, left, right, o);
  EXPECT_FALSE(r.pairs[3].used);
  EXPECT_FALSE(r.pairs[7].used);
  EXPECT_EQ(r.pairs_used, 28);
  EXPECT_LT(TranslationDistance(r.T_right_left, T_right_left), 0.5);
  // The rig's tilt about x trades against the right camera's cy (both shift the right
  // image vertically), so the rotation is known less well than the triangulation.
  EXPECT_LT(RotationAngleBetween(r.T_right_left, T_right_left), 0.003);
  // Triangulation with the true rig is exact for exact pixels.
  const StereoRig truth{left, right, T_right_left};
  const Eigen::Vector3d p(10, -20, 700);
  const Eigen::Vector3d back = Triangulate(truth, left.Project(p), right.Project(T_right_left * p));
  EXPECT_LT((back - p).norm(), 1e-6);
  const auto check = CheckNeighbourDistances({r.left, r.right, r.T_right_left}, kBoard, pairs);
  EXPECT_EQ(check.pairs_skipped.size(), 2u);
  // Pixel noise alone gives the true rig some error; the calibrated rig adds little to it.
  const auto truth_check = CheckNeighbourDistances(truth, kBoard, pairs);
  EXPECT_LT(check.mean_abs_error, 1.1 * truth_check.mean_abs_error);
  EXPECT_LT(std::abs(check.mean_error), 0.01);
}

// A board that moved slightly along the baseline between the two exposures passes the
// consistency gate but triangulates too large or small; the check's per-pair diagnostics
// predict that from the two cameras' own target poses.
TEST(StereoSyntheticTest, CheckPredictsTheBiasOfABoardMovedAlongTheBaseline) {
  const Camera left = ExampleCamera(), right = ExampleCamera();
  const Rigid3 T_right_left = Rigid3::FromAxisAngle(Eigen::Vector3d(0.002, 0.03, 0.001), Eigen::Vector3d(-53, 0.1, 2));
  PoseSamplingOptions po;
  po.min_distance = 600;
  po.max_distance = 800;
  const auto poses = RandomTargetPoses(left, kBoard, 3, 12, po);
  const double shifts[] = {0.0, 0.15, -0.1};  // mm along the left camera's x (about the baseline)
  std::vector<StereoPairObservations> pairs;
  for (size_t i = 0; i < poses.size(); ++i) {
    StereoPairObservations p{"l" + std::to_string(i), "r" + std::to_string(i), kBoard.Points(), {}, {}};
    const Rigid3 moved = Rigid3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(shifts[i], 0, 0)) * poses[i];
    for (const auto& x : p.object_points) {
      p.left_points.push_back(left.Project(poses[i] * x));
      p.right_points.push_back(right.Project(T_right_left * (moved * x)));
    }
    pairs.push_back(p);
  }
  const auto c = CheckNeighbourDistances({left, right, T_right_left}, kBoard, pairs);
  ASSERT_EQ(c.pairs.size(), 3u);  // all pass the 1 px gate
  EXPECT_LT(std::abs(c.pairs[0].cameras_disagree_along_baseline), 1e-6);
  EXPECT_LT(std::abs(c.pairs[0].mean_error), 1e-6);
  for (int i : {1, 2}) {
    // The right view saw the board shifted: the cameras disagree by the shift (the left
    // view's target position minus the right view's, along the baseline, which is -x) ...
    EXPECT_NEAR(c.pairs[i].cameras_disagree_along_baseline, shifts[i], 0.1 * std::abs(shifts[i])) << i;
    // ... and the triangulated board is off by what that predicts (0.15 / 53 of 20 mm).
    EXPECT_GT(std::abs(c.pairs[i].mean_error), 0.02) << i;
    EXPECT_NEAR(c.pairs[i].mean_error, c.pairs[i].predicted_bias, 0.15 * std::abs(c.pairs[i].predicted_bias)) << i;
  }
}

// The metric focal scale: a board deformation outside the model (a twist, z = c x y)
// biases a reprojection-only solve's depth against its width, which the triangulated
// neighbour distances reveal; scaling the focal lengths until the calibration pairs
// triangulate to the spacing brings held-out pairs' distances back. Without a deformation
// the model misses, the scale stays at 1 within the noise.
TEST(StereoSyntheticTest, MetricFocalScaleCorrectsDepthOnHeldOutPairs) {
  const Camera left = ExampleCamera();
  Camera right = ExampleCamera();
  right.mutable_params()[2] = 700;
  const Rigid3 T_right_left = Rigid3::FromAxisAngle(Eigen::Vector3d(0.002, 0.03, 0.001), Eigen::Vector3d(-53, 0.1, 2));
  PoseSamplingOptions po;
  po.min_distance = 550;
  po.max_distance = 900;
  po.max_tilt_deg = 45;
  const auto poses = RandomTargetPoses(left, kBoard, 60, 21, po);
  for (const double twist : {0.0, 1.0}) {  // mm at the board's corners
    std::mt19937 rng(4);
    std::normal_distribution<double> noise(0, 0.03);
    std::vector<StereoPairObservations> calib, test;
    for (size_t i = 0; i < poses.size(); ++i) {
      StereoPairObservations p{"l" + std::to_string(i), "r" + std::to_string(i), kBoard.Points(), {}, {}};
      for (const auto& x : p.object_points) {
        const double xn = x.x() / 80 - 1, yn = x.y() / 60 - 1;  // -1..1 over the 160 x 120 mm grid
        const Eigen::Vector3d warped(x.x(), x.y(), twist * xn * yn);
        p.left_points.push_back(left.Project(poses[i] * warped) + Eigen::Vector2d(noise(rng), noise(rng)));
        p.right_points.push_back(right.Project(T_right_left * (poses[i] * warped)) + Eigen::Vector2d(noise(rng), noise(rng)));
      }
      (i < 40 ? calib : test).push_back(p);
    }
    StereoCalibrationOptions with, without;
    with.mono.compute_std_dev = without.mono.compute_std_dev = false;
    without.metric_focal_scale = false;
    const auto a = CalibrateStereo(calib, left, right, with);
    const auto b = CalibrateStereo(calib, left, right, without);
    const auto ca = CheckNeighbourDistances({a.left, a.right, a.T_right_left}, kBoard, test);
    const auto cb = CheckNeighbourDistances({b.left, b.right, b.T_right_left}, kBoard, test);
    // The true rig on the same noisy corners (noise alone lengthens distances a little).
    const auto ct = CheckNeighbourDistances({left, right, T_right_left}, kBoard, test);
    std::printf("twist %.1f mm: scale %.5f (fx %.2f, without %.2f, truth %.2f); held-out bias %+.4f / MAE %.4f with, "
                "%+.4f / %.4f without, true rig %+.4f / %.4f\n",
                twist, a.focal_scale, a.left.fx(), b.left.fx(), left.fx(), ca.mean_error, ca.mean_abs_error,
                cb.mean_error, cb.mean_abs_error, ct.mean_error, ct.mean_abs_error);
    // The reported figures are what the shared definition gives on the pairs used
    // (recomputed here with each pair's rigid board pose instead of the solve's).
    if (a.metric_computed) {
      std::vector<StereoPairObservations> used;
      for (size_t i = 0; i < calib.size(); ++i)
        if (a.pairs[i].used) used.push_back(calib[i]);
      const auto self = CheckNeighbourDistances({a.left, a.right, a.T_right_left}, kBoard, used, 1e9);
      std::printf("  calibration pairs: reported bias after the step %+.5f, recomputed %+.5f (before %+.5f)\n",
                  a.metric_bias_after, self.mean_error, a.metric_bias_before);
      EXPECT_NEAR(self.mean_error, a.metric_bias_after, 5e-4);
    }
    // The cross-validation's evidence is reported with the decision.
    ASSERT_EQ(a.metric_cv.folds.size(), 5u);
    std::printf("  cross-validation: held-out bias %+.5f with, %+.5f without, MAE %.5f / %.5f, RMS %.5f / %.5f, %d of "
                "5 folds helped\n",
                a.metric_cv.bias_with, a.metric_cv.bias_without, a.metric_cv.mae_with, a.metric_cv.mae_without,
                a.metric_cv.rms_with, a.metric_cv.rms_without, a.metric_cv.folds_helped);
    for (const auto& f : a.metric_cv.folds) {
      EXPECT_EQ(f.train_pairs, 32);
      EXPECT_GE(f.test_pairs_checked, 1);  // those one rigid board pose fits (the twist costs some)
      EXPECT_EQ(f.test_distances, 110 * f.test_pairs_checked);  // 8 x 7 + 9 x 6 neighbours a pair
    }
    EXPECT_EQ(a.focal_scale != 1.0, a.metric_cv.helps);
    if (twist == 0) {
      // Measured: scale 0.99982, fx 2599.25 (truth 2600), the same held-out MAE.
      EXPECT_NEAR(a.focal_scale, 1.0, 1e-3);
      EXPECT_NEAR(a.left.fx(), left.fx(), 2.0);
      EXPECT_LT(ca.mean_abs_error, 1.01 * cb.mean_abs_error);
    } else {
      // Held-out bias against the true rig's: measured -0.0116 mm without, -0.0001 mm with.
      // The focal lengths themselves do not land on the truth (2592.7 without, 2606.3
      // with): the twist misleads other parameters too; the scale restores metric depth.
      EXPECT_GT(std::abs(cb.mean_error - ct.mean_error), 0.005);
      // The twist biases every fold alike: the held-out pairs confirm the step.
      EXPECT_TRUE(a.metric_cv.helps);
      EXPECT_GE(a.metric_cv.folds_helped, 4);  // measured: 4 of 5
      // Most of the held-out bias goes (measured -0.0184 -> -0.0056 mm).
      EXPECT_LT(std::abs(a.metric_cv.bias_with), 0.5 * std::abs(a.metric_cv.bias_without));
      EXPECT_LT(std::abs(ca.mean_error - ct.mean_error), 0.3 * std::abs(cb.mean_error - ct.mean_error));
      // When no scale within the allowed range fits, the step is not applied and says why.
      StereoCalibrationOptions narrow = with;
      narrow.metric_max_scale = 1e-3;  // the twist needs about 5e-3
      const auto n = CalibrateStereo(calib, left, right, narrow);
      EXPECT_EQ(n.focal_scale, 1.0);
      EXPECT_FALSE(n.metric_note.empty());
      EXPECT_NEAR(n.left.fx(), b.left.fx(), 1e-3);
      EXPECT_TRUE(a.metric_note.empty()) << a.metric_note;
      // The same board in metres (the same pixels): the same scale, the rig in metres.
      std::vector<StereoPairObservations> metres = calib;
      for (auto& p : metres)
        for (auto& x : p.object_points) x *= 1e-3;
      const auto m = CalibrateStereo(metres, left, right, with);
      EXPECT_NEAR(m.focal_scale, a.focal_scale, 1e-5);
      EXPECT_NEAR(m.T_right_left.translation().norm() * 1e3, a.T_right_left.translation().norm(), 1e-3);
    }
  }
}

}  // namespace
}  // namespace flexvi

namespace flexvi {
namespace {

// cv::stereoCalibrate's objective on the same detections: our optimum is at least as good,
// refining the intrinsics (from each camera's cv::calibrateCamera) or holding them fixed.
TEST(StereoRealTest, AtLeastAsGoodAsOpenCVStereoCalibrate) {
  const RealStereoData* data = LoadReal();
  if (!data) GTEST_SKIP() << "no ../shared/data (real images); skipped";
  const std::vector<StereoPairObservations> pairs(data->pairs.begin(), data->pairs.begin() + 30);
  for (bool fixed : {false, true}) {
    const OpenCVStereoCalibration cv_result = StereoCalibrateWithOpenCV(pairs, data->width, data->height, !fixed);
    const double cv_rms = cv_result.rms;
    StereoCalibrationOptions o = StereoCalibrationOptions::OpenCVCompatible();
    o.mono.compute_std_dev = false;
    o.fix_intrinsics = fixed;
    const auto ours = CalibrateStereo(pairs, cv_result.left_start, cv_result.right_start, o);
    EXPECT_EQ(ours.pairs_used, 30);
    EXPECT_LE(ours.rms_px, cv_rms * (1 + 1e-6)) << (fixed ? "fixed" : "refined");
    std::printf("stereo %s: ours rms %.6f, cv::stereoCalibrate %.6f\n", fixed ? "fixed" : "refined", ours.rms_px, cv_rms);
    if (fixed) {
      EXPECT_LT((ours.T_right_left.translation() - cv_result.rig.T_right_left.translation()).norm(), 0.05);  // mm
    }
  }
}

}  // namespace
}  // namespace flexvi

namespace flexvi {
namespace {

// Stereo std devs against held-out data: the odd and the even pairs calibrated apart must
// differ, figure by figure (both cameras' fx fy cx cy, the rig's rotation vector, T and
// baseline), by what their std devs predict: |a - b| / sqrt(sa^2 + sb^2) below 3.5 for
// every figure, and not far below 1 on average (RMS above 0.3: std devs not inflated). The
// covariance's figures are printed beside (issue 9: the stereo step moved cy by 10 of them).
TEST(StereoRealTest, StdDevPredictsDisjointHalves) {
  const RealStereoData* data = LoadReal();
  if (!data) GTEST_SKIP() << "no ../shared/data (real images); skipped";
  std::vector<StereoPairObservations> half[2];
  for (size_t i = 0; i < data->pairs.size(); ++i) half[i % 2].push_back(data->pairs[i]);
  StereoCalibrationResult r[2];
  for (int h = 0; h < 2; ++h) {
    MonoCalibrationOptions start;
    start.compute_std_dev = false;
    const auto left = CalibrateCamera(Views(half[h], true), data->width, data->height, start);
    const auto right = CalibrateCamera(Views(half[h], false), data->width, data->height, start);
    r[h] = CalibrateStereo(half[h], left.camera, right.camera, {});
    ASSERT_EQ(r[h].rig_std_dev_status, StdDevStatus::kEstimated);
    ASSERT_EQ(r[h].rig_std_dev_covariance_status, StdDevStatus::kEstimated);
    EXPECT_TRUE(r[h].converged);
  }
  struct Figure { std::string name; double value[2], sd[2], cov[2]; };
  std::vector<Figure> figures;
  for (int side = 0; side < 2; ++side)
    for (int i = 0; i < 4; ++i) {
      Figure f{std::string(side ? "right " : "left ") + IntrinsicNames()[i], {}, {}, {}};
      for (int h = 0; h < 2; ++h) {
        const auto& sd = side ? r[h].right_std_dev : r[h].left_std_dev;
        const auto& cov = side ? r[h].right_std_dev_covariance : r[h].left_std_dev_covariance;
        ASSERT_EQ(sd.status[i], StdDevStatus::kEstimated);
        f.value[h] = (side ? r[h].right : r[h].left).params()[i];
        f.sd[h] = sd.value[i];
        f.cov[h] = cov.value[i];
      }
      figures.push_back(f);
    }
  for (int k = 0; k < 7; ++k) {
    Figure f{k < 3 ? std::string("rotation ") + "xyz"[k] + " deg" : k < 6 ? std::string("T ") + "xyz"[k - 3] : "baseline",
             {}, {}, {}};
    for (int h = 0; h < 2; ++h) {
      const Eigen::Vector3d rv = r[h].T_right_left.AxisAngle() * 180 / M_PI, t = r[h].T_right_left.translation();
      f.value[h] = k < 3 ? rv[k] : k < 6 ? t[k - 3] : t.norm();
      f.sd[h] = k < 3 ? r[h].rotation_std_deg[k] : k < 6 ? r[h].translation_std[k - 3] : r[h].baseline_std;
      f.cov[h] = k < 3 ? r[h].rotation_std_deg_covariance[k] : k < 6 ? r[h].translation_std_covariance[k - 3]
                                                                     : r[h].baseline_std_covariance;
    }
    figures.push_back(f);
  }
  double sum_z2 = 0;
  for (const auto& f : figures) {
    const double d = f.value[0] - f.value[1];
    const double z = std::abs(d) / std::hypot(f.sd[0], f.sd[1]);
    const double z_cov = std::abs(d) / std::hypot(f.cov[0], f.cov[1]);
    std::printf("%-16s halves differ by %9.4f: %5.2f std_dev (%.4f, %.4f), %6.2f covariance std devs\n",
                f.name.c_str(), d, z, f.sd[0], f.sd[1], z_cov);
    EXPECT_LT(z, 3.5) << f.name;
    sum_z2 += z * z;
  }
  const double rms_z = std::sqrt(sum_z2 / figures.size());
  std::printf("RMS difference in std devs: %.2f (%s; %s)\n", rms_z, r[0].std_dev_method.c_str(), r[1].std_dev_method.c_str());
  EXPECT_GT(rms_z, 0.3);
}

}  // namespace
}  // namespace flexvi

namespace flexvi {
namespace {

// One view's RMS reprojection error under a camera with the pose cv::solvePnP finds for
// it (independent of flexvi's solvers): the board's points bowed by `warp` as the
// calibration's model has it (z = w0 (1 - xn^2) + w1 (1 - yn^2) over the board's extent),
// the pose by IPPE on the flat board, refined by SOLVEPNP_ITERATIVE on the bowed one.
double SolvePnPViewRms(const Camera& camera, const std::vector<Eigen::Vector3d>& obj,
                       const std::vector<Eigen::Vector2d>& img, const Eigen::Vector2d& warp) {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const auto& p : obj) x0 = std::min(x0, p.x()), x1 = std::max(x1, p.x()), y0 = std::min(y0, p.y()), y1 = std::max(y1, p.y());
  std::vector<cv::Point3d> flat, bowed;
  std::vector<cv::Point2d> pixels;
  for (size_t i = 0; i < obj.size(); ++i) {
    const double xn = 2 * (obj[i].x() - x0) / (x1 - x0) - 1, yn = 2 * (obj[i].y() - y0) / (y1 - y0) - 1;
    flat.emplace_back(obj[i].x(), obj[i].y(), obj[i].z());
    bowed.emplace_back(obj[i].x(), obj[i].y(), obj[i].z() + warp.x() * (1 - xn * xn) + warp.y() * (1 - yn * yn));
    pixels.emplace_back(img[i].x(), img[i].y());
  }
  cv::Mat k, rvec, tvec;
  cv::eigen2cv(camera.CameraMatrix(), k);
  const cv::Mat d(camera.Distortion(), true);
  cv::solvePnP(flat, pixels, k, d, rvec, tvec, false, cv::SOLVEPNP_IPPE);
  cv::solvePnP(bowed, pixels, k, d, rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
  std::vector<cv::Point2d> projected;
  cv::projectPoints(bowed, rvec, tvec, k, d, projected);
  double sq = 0;
  for (size_t i = 0; i < pixels.size(); ++i) {
    const cv::Point2d e = projected[i] - pixels[i];
    sq += e.dot(e);
  }
  return std::sqrt(sq / pixels.size());
}

// Every rejected pair's and used pair's RMS against solvePnP under the result's cameras:
// a rejected view's RMS is solvePnP's (its own best pose, to the solvers' tolerance), a
// used view's at least solvePnP's (one pose for both views and the rig cannot fit a view
// better than its own best pose). Returns the rejected pairs' count.
int ExpectPairRmsAgreesWithSolvePnP(const StereoCalibrationResult& r, const std::vector<StereoPairObservations>& pairs,
                                    double tolerance_px) {
  int rejected = 0;
  for (size_t v = 0; v < pairs.size(); ++v) {
    const auto& rep = r.pairs[v];
    const auto& p = pairs[v];
    std::vector<Eigen::Vector2d> right = p.right_points;
    if (rep.right_renumbered) std::reverse(right.begin(), right.end());
    const double cv_left = SolvePnPViewRms(r.left, p.object_points, p.left_points, r.board_warp);
    const double cv_right = SolvePnPViewRms(r.right, p.object_points, right, r.board_warp);
    if (rep.used) {
      if (rep.left_rejected.empty()) EXPECT_GE(rep.left_rms_px, cv_left - tolerance_px) << p.left_file;
      if (rep.right_rejected.empty()) EXPECT_GE(rep.right_rms_px, cv_right - tolerance_px) << p.right_file;
      continue;
    }
    ++rejected;
    EXPECT_NEAR(rep.left_rms_px, cv_left, tolerance_px) << p.left_file;
    EXPECT_NEAR(rep.right_rms_px, cv_right, tolerance_px) << p.right_file;
    std::printf("rejected %s / %s: left %.4f px (solvePnP %.4f), right %.4f px (solvePnP %.4f)\n",
                p.left_file.c_str(), p.right_file.c_str(), rep.left_rms_px, cv_left, rep.right_rms_px, cv_right);
  }
  return rejected;
}

// Pairs of views of the board at `count` random poses (RandomTargetPoses, seed `seed`)
// through a rig, with 0.1 px of noise (seed `seed`); `moved` (may be empty) gives pair i's
// board pose in the right exposure from the left's (a board moved between them).
std::vector<StereoPairObservations> SyntheticPairs(const Camera& left, const Camera& right, const Rigid3& T_right_left,
                                                   int count, int seed,
                                                   const std::function<Rigid3(size_t, const Rigid3&)>& moved = {}) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, 0.1);
  PoseSamplingOptions po;
  po.min_distance = 600;
  const auto poses = RandomTargetPoses(left, kBoard, count, seed, po);
  std::vector<StereoPairObservations> pairs;
  for (size_t i = 0; i < poses.size(); ++i) {
    StereoPairObservations p{"l" + std::to_string(i), "r" + std::to_string(i), kBoard.Points(), {}, {}};
    const Rigid3 right_pose = moved ? moved(i, poses[i]) : poses[i];
    for (const auto& x : p.object_points) {
      p.left_points.push_back(left.Project(poses[i] * x) + Eigen::Vector2d(noise(rng), noise(rng)));
      p.right_points.push_back(right.Project(T_right_left * (right_pose * x)) + Eigen::Vector2d(noise(rng), noise(rng)));
    }
    pairs.push_back(p);
  }
  return pairs;
}

// With fx tied to fy (fix_aspect_ratio) fx is aspect_ratio fy, so its std dev is
// aspect_ratio times fy's under either method: the bootstrap's is the scatter of the
// resamples' fx (their fy scaled), as the camera solver has it. The stereo bootstrap
// called the tied fx "fixed", with no figure, before the two shared one std dev assembly.
TEST(StereoSyntheticTest, TiedFxStdDevIsTheResamplesScatter) {
  const Camera left = ExampleCamera();
  Camera right = ExampleCamera();
  right.mutable_params()[2] = 700;
  const Rigid3 T_right_left = Rigid3::FromAxisAngle(Eigen::Vector3d(0.01, -0.08, 0.005), Eigen::Vector3d(-120, 2, 5));
  const auto pairs = SyntheticPairs(left, right, T_right_left, 12, 5);
  StereoCalibrationOptions o;
  o.mono.fix_aspect_ratio = true;
  o.mono.aspect_ratio = 2600.0 / 2598.0;  // ExampleCamera's
  o.mono.std_dev_options.bootstrap_samples = 20;
  o.metric_focal_scale = false;
  const auto r = CalibrateStereo(pairs, left, right, o);
  ASSERT_EQ(r.bootstrap_resamples.size(), 20u);
  for (bool is_left : {true, false}) {
    std::vector<std::vector<double>> fx;
    for (const auto& k : r.bootstrap_resamples) fx.push_back({is_left ? k.left[0] : k.right[0]});
    const IntrinsicsStdDev& sd = is_left ? r.left_std_dev : r.right_std_dev;
    const IntrinsicsStdDev& cov = is_left ? r.left_std_dev_covariance : r.right_std_dev_covariance;
    ASSERT_EQ(sd.status[0], StdDevStatus::kEstimated);
    EXPECT_NEAR(sd.value[0], ColumnStdDev(fx)[0], 1e-9 * sd.value[0]);
    EXPECT_NEAR(sd.value[0], o.mono.aspect_ratio * sd.value[1], 1e-12 * sd.value[0]);
    ASSERT_EQ(cov.status[0], StdDevStatus::kEstimated);
    EXPECT_NEAR(cov.value[0], o.mono.aspect_ratio * cov.value[1], 1e-12 * cov.value[0]);
  }
}

// Issue 23: rejected pairs were given RMS figures of 64-75 px, their views projected with
// board poses from the starting cameras through the final ones. Starting cameras 3% off
// in fx and 15 px off in cx make such poses wrong by far more than the noise.
TEST(StereoSyntheticTest, RejectedPairsRmsIsEachViewsOwnUnderTheFinalCameras) {
  const Camera left = ExampleCamera();
  Camera right = ExampleCamera();
  right.mutable_params()[2] = 700;
  const Rigid3 T_right_left = Rigid3::FromAxisAngle(Eigen::Vector3d(0.01, -0.08, 0.005), Eigen::Vector3d(-120, 2, 5));
  // Pairs 2 and 9: the board moved 6 mm and turned between the exposures.
  const auto pairs = SyntheticPairs(left, right, T_right_left, 24, 23, [](size_t i, const Rigid3& pose) {
    return (i == 2 || i == 9) ? Rigid3::FromAxisAngle(Eigen::Vector3d(0, 0.02, 0), Eigen::Vector3d(6, 0, 0)) * pose
                              : pose;
  });
  Camera left0 = left, right0 = right;
  left0.mutable_params()[0] *= 1.03, left0.mutable_params()[1] *= 1.03, left0.mutable_params()[2] += 15;
  right0.mutable_params()[0] *= 0.97, right0.mutable_params()[1] *= 0.97, right0.mutable_params()[3] -= 15;
  StereoCalibrationOptions o;
  o.mono.compute_std_dev = false;
  const auto r = CalibrateStereo(pairs, left0, right0, o);
  ASSERT_FALSE(r.pairs[2].used);
  ASSERT_FALSE(r.pairs[9].used);
  EXPECT_EQ(ExpectPairRmsAgreesWithSolvePnP(r, pairs, 1e-3), 2);
  // Under its own pose each view is fitted to the noise (0.1 px a coordinate: 0.14 px).
  for (int v : {2, 9}) {
    EXPECT_LT(r.pairs[v].left_rms_px, 0.2);
    EXPECT_LT(r.pairs[v].right_rms_px, 0.2);
  }
  // The pose kept for a rejected pair is its left view's own under the final left camera.
  EXPECT_LT((r.left.Project(r.T_left_target[2] * pairs[2].object_points[0]) - pairs[2].left_points[0]).norm(), 0.5);
}

// The same on the real captures (issue 23 measured 63.9-67.9 and 71.4-75.5 px for the
// rejected pairs; a solvePnP with the rig's M1/D1 0.17 and 0.19 px).
TEST(StereoRealTest, RejectedPairsRmsAgreesWithSolvePnP) {
  const RealStereoData* data = LoadReal();
  if (!data) GTEST_SKIP() << "no ../shared/data (real images); skipped";
  const std::vector<StereoPairObservations> pairs(data->pairs.begin(), data->pairs.begin() + 40);
  StereoCalibrationOptions o;
  o.mono.compute_std_dev = false;
  o.metric_cv_folds = 0;  // the RMS figures do not depend on how the step was decided
  const auto left = CalibrateCamera(Views(pairs, true), data->width, data->height, o.mono);
  const auto right = CalibrateCamera(Views(pairs, false), data->width, data->height, o.mono);
  const auto r = CalibrateStereo(pairs, left.camera, right.camera, o);
  const int rejected = ExpectPairRmsAgreesWithSolvePnP(r, pairs, 2e-3);
  EXPECT_GE(rejected, 3);  // about a third of these captures are not simultaneous
  for (const auto& p : r.pairs)
    if (!p.used) {
      EXPECT_LT(p.left_rms_px, 0.5) << p.left_file;
      EXPECT_LT(p.right_rms_px, 0.5) << p.right_file;
    }
}

}  // namespace
}  // namespace flexvi
