#include "flexvi/calib/mono_calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <random>

#include "flexvi/testing/opencv_reference.h"
#include "flexvi/calib/reprojection_cost.h"
#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/synth/projected_views.h"

namespace flexvi {
namespace {

const Pattern kBoard = Pattern::Parse("chessboard:9x7:20");

std::vector<ViewObservations> SyntheticViews(const Camera& camera, int count, double noise_px, uint64_t seed) {
  return ProjectedViews(camera, kBoard, count, noise_px, seed);
}

// Same objective and optimum as OpenCV, and the same covariance, under each flag set.
void ExpectSameAsOpenCV(const std::vector<ViewObservations>& views, int w, int h,
                        MonoCalibrationOptions o, const std::string& label) {
  o.std_dev_options.method = StdDevMethod::kCovariance;  // compared with OpenCV's covariance
  const MonoCalibrationResult ours = CalibrateCamera(views, w, h, o);
  const OpenCVCalibration cv = CalibrateWithOpenCV(views, w, h, OpenCVCalibrationFlags(o));
  EXPECT_LE(ours.rms_px, cv.rms * (1 + 1e-6)) << label;
  EXPECT_NEAR(ours.rms_px, cv.rms, cv.rms * 1e-3) << label;
  // OpenCV's std-dev vector: fx fy cx cy k1 k2 p1 p2 k3 k4 k5 k6 ...
  const auto& p = ours.camera.params();
  const double cvp[kNumIntrinsics] = {cv.camera_matrix(0, 0), cv.camera_matrix(1, 1), cv.camera_matrix(0, 2), cv.camera_matrix(1, 2), cv.distortion[0],
                                      cv.distortion[1], cv.distortion[2], cv.distortion[3], cv.distortion.size() > 4 ? cv.distortion[4] : 0,
                                      cv.distortion.size() > 5 ? cv.distortion[5] : 0, cv.distortion.size() > 6 ? cv.distortion[6] : 0,
                                      cv.distortion.size() > 7 ? cv.distortion[7] : 0};
  const int n = o.model == DistortionModel::kRational8 ? 12 : 9;
  int free_params = 6 * static_cast<int>(views.size());
  for (int i = 0; i < n; ++i) free_params += cv.std_dev[i] != 0;
  const double points = ours.points_used;
  const double opencv_to_ours = std::sqrt((points - free_params) / (2 * points - free_params));
  for (int i = 0; i < n; ++i) {
    const double sd = cv.std_dev[i];
    if (sd == 0 && i == 0 && o.fix_aspect_ratio) {  // fx tied to fy in both
      EXPECT_NEAR(p[0] / p[1], cvp[0] / cvp[1], 1e-12) << label;
      continue;
    }
    if (sd == 0) {  // fixed in both
      EXPECT_NEAR(p[i], cvp[i], 1e-9 * (1 + std::abs(cvp[i]))) << label << " " << IntrinsicNames()[i];
      continue;
    }
    EXPECT_LT(std::abs(p[i] - cvp[i]), 0.1 * sd) << label << " " << IntrinsicNames()[i];
    // OpenCV scales the covariance by sum(r^2) / (points - params); the residual variance
    // per coordinate is sum(r^2) / (2 points - params), which is what we use (checked
    // against Monte-Carlo truth below). Same Jacobian, so the ratio is exactly that.
    EXPECT_NEAR(ours.std_dev_covariance[i], sd * opencv_to_ours, 0.01 * sd) << label << " std " << IntrinsicNames()[i];
  }
}

TEST(MonoCalibrationTest, NoiseFreeRecoversTruth) {
  const Camera truth = ExampleCamera();
  const auto views = SyntheticViews(truth, 15, 0.0, 1);
  const auto r = CalibrateCamera(views, truth.width(), truth.height(), MonoCalibrationOptions());
  EXPECT_LT(r.rms_px, 1e-6);
  for (int i = 0; i < 9; ++i)
    EXPECT_NEAR(r.camera.params()[i], truth.params()[i], 1e-6 * (1 + std::abs(truth.params()[i])))
        << IntrinsicNames()[i];
  EXPECT_NEAR(r.board_warp.norm(), 0.0, 1e-6);
  EXPECT_TRUE(r.rejected_points.empty());
}

TEST(MonoCalibrationTest, MatchesOpenCVOnSyntheticPointsUnderEveryFlag) {
  const Camera truth = ExampleCamera();
  const auto views = SyntheticViews(truth, 20, 0.25, 2);
  MonoCalibrationOptions o = MonoCalibrationOptions::OpenCVCompatible();
  ExpectSameAsOpenCV(views, truth.width(), truth.height(), o, "default");
  o.fix_principal_point = true;
  ExpectSameAsOpenCV(views, truth.width(), truth.height(), o, "fix principal point");
  o = MonoCalibrationOptions::OpenCVCompatible();
  o.zero_tangential = true;
  o.fix_k3 = true;
  ExpectSameAsOpenCV(views, truth.width(), truth.height(), o, "zero tangential, fix k3");
  o = MonoCalibrationOptions::OpenCVCompatible();
  o.fix_aspect_ratio = true;  // OpenCV keeps the ratio of its input matrix: identity -> 1
  ExpectSameAsOpenCV(views, truth.width(), truth.height(), o, "fix aspect ratio");
  o = MonoCalibrationOptions::OpenCVCompatible();
  o.model = DistortionModel::kRational8;
  const MonoCalibrationResult rational = CalibrateCamera(views, truth.width(), truth.height(), o);
  const OpenCVCalibration cvr = CalibrateWithOpenCV(views, truth.width(), truth.height(), OpenCVCalibrationFlags(o));
  // The rational model is poorly conditioned; the optimum must be at least as good.
  EXPECT_LE(rational.rms_px, cvr.rms * (1 + 1e-6));
}

// The standard deviations predict the real spread of the estimates over noise draws.
TEST(MonoCalibrationTest, StdDevMatchesMonteCarloSpread) {
  const Camera truth = ExampleCamera();
  const auto poses_seed = 21;
  // Enough trials to tell the divisors apart: ours (2N - P) and OpenCV's (N - P) differ by
  // sqrt(1791 / 846) = 1.455 here (945 points, 99 parameters); with 250 trials the ratio
  // below is known to +-0.045 (1 sigma), so the right one passes the 0.15 band at 3.3 sigma
  // and the wrong one fails it by 6.8 sigma.
  const int trials = 250;
  std::vector<double> fx, cy;
  double predicted_fx = 0, predicted_cy = 0;
  for (int t = 0; t < trials; ++t) {
    // Same poses (seed), new noise: re-project with noise drawn from the trial's seed.
    auto views = SyntheticViews(truth, 15, 0.0, poses_seed);
    std::mt19937 rng(1000 + t);
    std::normal_distribution<double> noise(0, 0.3);
    for (auto& v : views)
      for (auto& p : v.image_points) p += Eigen::Vector2d(noise(rng), noise(rng));
    MonoCalibrationOptions o = MonoCalibrationOptions::OpenCVCompatible();
    o.std_dev_options.method = StdDevMethod::kCovariance;  // independent noise: the covariance is exact
    const auto r = CalibrateCamera(views, truth.width(), truth.height(), o);
    EXPECT_EQ(r.std_dev_status[0], StdDevStatus::kEstimated);
    fx.push_back(r.camera.fx());
    cy.push_back(r.camera.cy());
    predicted_fx += r.std_dev[0] / trials;
    predicted_cy += r.std_dev[3] / trials;
  }
  auto spread = [](const std::vector<double>& v) {
    double m = 0, s = 0;
    for (double x : v) m += x / v.size();
    for (double x : v) s += (x - m) * (x - m) / (v.size() - 1);
    return std::sqrt(s);
  };
  std::printf("Monte-Carlo spread / predicted std dev over %d trials: fx %.3f, cy %.3f\n", trials,
              spread(fx) / predicted_fx, spread(cy) / predicted_cy);
  EXPECT_NEAR(spread(fx) / predicted_fx, 1.0, 0.15);
  EXPECT_NEAR(spread(cy) / predicted_cy, 1.0, 0.15);
}

// The bootstrap's resamples (chord steps from the optimum, stopped at the resample
// tolerance) must give, on the same draws (same seed), the std devs of resamples that Ceres
// solves to the end (tolerance 1e-14), as the previous implementation's (Ceres from its
// default trust region, twice the iterations) did; and the same figures for a seed whatever
// the threads.
TEST(MonoCalibrationTest, BootstrapResamplesReachTheirOptimum) {
  const Camera truth = ExampleCamera();
  const auto views = SyntheticViews(truth, 30, 0.3, 5);
  MonoCalibrationOptions o;  // default model: bow, corner rejection, bootstrap std devs
  o.std_dev_options.threads = 2;
  const MonoCalibrationResult fast = CalibrateCamera(views, truth.width(), truth.height(), o);
  MonoCalibrationOptions previous = o;  // the implementation before: Ceres from its default radius
  previous.std_dev_options.resample_solver = ResampleSolverKind::kCeres;
  previous.std_dev_options.resample_trust_region_radius = 1e4;
  const MonoCalibrationResult before = CalibrateCamera(views, truth.width(), truth.height(), previous);
  MonoCalibrationOptions exact = o;  // Ceres, solved to the end
  exact.std_dev_options.resample_solver = ResampleSolverKind::kCeres;
  exact.std_dev_options.resample_function_tolerance = 1e-14;
  exact.max_iterations = 500;
  const MonoCalibrationResult reference = CalibrateCamera(views, truth.width(), truth.height(), exact);
  o.std_dev_options.threads = 1;
  const MonoCalibrationResult one_thread = CalibrateCamera(views, truth.width(), truth.height(), o);
  for (const auto* r : {&fast, &before, &reference}) {
    EXPECT_EQ(r->std_dev_method, "bootstrap over views (100 resamples of 30 views, seed 1)");
    for (const auto& w : r->warnings) EXPECT_EQ(w.find("before converging"), std::string::npos) << w;
  }
  for (int i = 0; i < 9; ++i) {
    ASSERT_EQ(fast.std_dev_status[i], StdDevStatus::kEstimated);
    const double ref = reference.std_dev[i];
    EXPECT_GT(ref, 0.3 * reference.std_dev_covariance[i]) << IntrinsicNames()[i];
    EXPECT_NEAR(fast.std_dev[i], ref, 0.002 * ref) << IntrinsicNames()[i];
    EXPECT_NEAR(before.std_dev[i], ref, 0.005 * ref) << IntrinsicNames()[i];
    EXPECT_EQ(one_thread.std_dev[i], fast.std_dev[i]) << IntrinsicNames()[i];
  }
  for (int c = 0; c < 2; ++c) EXPECT_NEAR(fast.board_warp_std[c], reference.board_warp_std[c], 0.005 * reference.board_warp_std[c]);
  double worst_fast = 0, worst_before = 0;
  for (int i = 0; i < 9; ++i) {
    worst_fast = std::max(worst_fast, std::abs(fast.std_dev[i] / reference.std_dev[i] - 1));
    worst_before = std::max(worst_before, std::abs(before.std_dev[i] / reference.std_dev[i] - 1));
  }
  std::printf("bootstrap std devs against resamples solved to the end: now %.2g, before %.2g (largest relative difference)\n",
              worst_fast, worst_before);
}

// Few views and large noise (15 views, 0.5 px): resamples far from the whole set's
// optimum, where a chord step can raise the cost and Levenberg-Marquardt finishes the solve
// (33 of the 60 here; none of the 100 on the 95 real views). Every resample, handed over
// or not, reaches the optimum Ceres reaches on the same draw when solved to the end (to 1%
// of a std dev).
TEST(MonoCalibrationTest, ResamplesHandedOverReachTheirOptimum) {
  const Camera truth = ExampleCamera();
  const auto views = SyntheticViews(truth, 15, 0.5, 7);
  MonoCalibrationOptions o;
  o.outlier_sigmas = 0;  // the same points in both solves
  o.std_dev_options.bootstrap_samples = 60;
  const MonoCalibrationResult chord = CalibrateCamera(views, truth.width(), truth.height(), o);
  MonoCalibrationOptions exact = o;
  exact.std_dev_options.resample_solver = ResampleSolverKind::kCeres;
  exact.std_dev_options.resample_function_tolerance = 1e-14;
  exact.max_iterations = 500;
  const MonoCalibrationResult reference = CalibrateCamera(views, truth.width(), truth.height(), exact);
  // The same draws (the same seed) in both: each resample compared with its twin.
  ASSERT_EQ(chord.bootstrap_resamples.size(), reference.bootstrap_resamples.size());
  int handed_over = 0;
  for (size_t b = 0; b < chord.bootstrap_resamples.size(); ++b) {
    const BootstrapResample& r = chord.bootstrap_resamples[b];
    const BootstrapResample& twin = reference.bootstrap_resamples[b];
    ASSERT_EQ(r.view_counts, twin.view_counts);
    handed_over += r.handed_over;
    EXPECT_LE(r.iterations, o.max_iterations);
    for (int i = 0; i < 9; ++i)
      EXPECT_NEAR(r.intrinsics[i], twin.intrinsics[i], 0.01 * reference.std_dev[i])
          << "resample " << b << " " << IntrinsicNames()[i] << (r.handed_over ? " (handed over)" : "");
  }
  std::printf("%d of %zu resamples handed over to Levenberg-Marquardt\n", handed_over, chord.bootstrap_resamples.size());
  EXPECT_GT(handed_over, 5);
  EXPECT_LT(handed_over, static_cast<int>(chord.bootstrap_resamples.size()));  // some chords converge
  for (const auto& w : chord.warnings) EXPECT_EQ(w.find("before converging"), std::string::npos) << w;
}

// Our Levenberg-Marquardt (the default) and Ceres' reach the same optimum: every free
// parameter within a thousandth of its standard deviation, the same RMS, the same corners
// rejected. `views` under `o`.
void ExpectSolversAgree(const std::vector<ViewObservations>& views, int w, int h, MonoCalibrationOptions o,
                        const std::string& label) {
  o.std_dev_options.method = StdDevMethod::kCovariance;
  o.solver = MonoSolverKind::kNormalEquations;
  const MonoCalibrationResult ours = CalibrateCamera(views, w, h, o);
  o.solver = MonoSolverKind::kCeres;
  const MonoCalibrationResult ceres = CalibrateCamera(views, w, h, o);
  EXPECT_TRUE(ours.converged) << label << ": " << ours.solver_message;
  EXPECT_NEAR(ours.rms_px, ceres.rms_px, 1e-6 * ceres.rms_px) << label;
  EXPECT_EQ(ours.rejected_points.size(), ceres.rejected_points.size()) << label;
  for (int i = 0; i < kNumIntrinsics; ++i) {
    // Where the views do not determine a parameter (the rational model's k1..k6 here, and
    // then no std dev is computed) the optimum is a valley: the RMS above is the comparison.
    if (ceres.std_dev_covariance_status[i] == StdDevStatus::kUndetermined ||
        ceres.std_dev_covariance_status[i] == StdDevStatus::kNotComputed)
      continue;
    if (ceres.std_dev_covariance_status[i] == StdDevStatus::kFixed) {
      EXPECT_NEAR(ours.camera.params()[i], ceres.camera.params()[i], 1e-9 * (1 + std::abs(ceres.camera.params()[i])))
          << label << " " << IntrinsicNames()[i];
      continue;
    }
    EXPECT_LT(std::abs(ours.camera.params()[i] - ceres.camera.params()[i]), 1e-3 * ceres.std_dev_covariance[i])
        << label << " " << IntrinsicNames()[i];
  }
  if (o.estimate_board_warp && ceres.board_warp_std_covariance.minCoeff() > 0)
    for (int c = 0; c < 2; ++c)
      EXPECT_LT(std::abs(ours.board_warp[c] - ceres.board_warp[c]), 1e-3 * ceres.board_warp_std_covariance[c]) << label;
}

TEST(MonoCalibrationTest, OwnSolverReachesCeresOptimum) {
  const Camera truth = ExampleCamera();
  const auto views = SyntheticViews(truth, 30, 0.3, 11);
  ExpectSolversAgree(views, truth.width(), truth.height(), {}, "default");
  ExpectSolversAgree(views, truth.width(), truth.height(), MonoCalibrationOptions::OpenCVCompatible(), "opencv");
  MonoCalibrationOptions o = MonoCalibrationOptions::OpenCVCompatible();
  o.fix_aspect_ratio = true;
  o.zero_tangential = true;
  ExpectSolversAgree(views, truth.width(), truth.height(), o, "aspect, no tangential");
  o = {};
  o.model = DistortionModel::kRational8;
  ExpectSolversAgree(views, truth.width(), truth.height(), o, "rational");
  // The true-intrinsics experiment's subsets: 12 views, from the closed form.
  o = MonoCalibrationOptions::OpenCVCompatible();
  o.function_tolerance = 1e-9;
  for (int k = 0; k < 10; ++k) {
    const auto subset = SyntheticViews(truth, 12, 0.3, 100 + k);
    ExpectSolversAgree(subset, truth.width(), truth.height(), o, "12 views, seed " + std::to_string(100 + k));
  }
  // Noise-free: the cost falls to rounding; the solve must still stop, converged, at the truth.
  MonoCalibrationOptions exact = MonoCalibrationOptions::OpenCVCompatible();
  exact.compute_std_dev = false;
  const MonoCalibrationResult r = CalibrateCamera(SyntheticViews(truth, 10, 0.0, 3), truth.width(), truth.height(), exact);
  EXPECT_TRUE(r.converged) << r.solver_message;
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(r.camera.params()[i], truth.params()[i], 1e-6) << IntrinsicNames()[i];
}

// From a starting camera (CalibrateCameraFrom) to the closed form's optimum; bad starts and
// fixed parameters are one-line errors.
TEST(MonoCalibrationTest, StartingCameraReachesTheClosedFormsOptimum) {
  const Camera truth = ExampleCamera();
  const auto views = SyntheticViews(truth, 20, 0.3, 21);
  for (const MonoCalibrationOptions& base : {MonoCalibrationOptions(), MonoCalibrationOptions::OpenCVCompatible()}) {
    MonoCalibrationOptions o = base;
    o.std_dev_options.method = StdDevMethod::kCovariance;
    const MonoCalibrationResult closed = CalibrateCamera(views, truth.width(), truth.height(), o);
    Camera start = truth;  // a nearby camera: the truth, moved by tens of std devs
    start.mutable_params()[0] += 30;
    start.mutable_params()[3] -= 20;
    start.mutable_params()[4] += 0.05;
    const MonoCalibrationResult warm = CalibrateCameraFrom(start, views, o);
    EXPECT_NEAR(warm.rms_px, closed.rms_px, 1e-6 * closed.rms_px);
    EXPECT_EQ(warm.rejected_points.size(), closed.rejected_points.size());
    for (int i = 0; i < 9; ++i)
      EXPECT_LT(std::abs(warm.camera.params()[i] - closed.camera.params()[i]), 1e-3 * closed.std_dev_covariance[i])
          << IntrinsicNames()[i];
  }
  MonoCalibrationOptions fixed;
  fixed.fix_k3 = true;
  EXPECT_THROW(CalibrateCameraFrom(truth, views, fixed), Error);
  MonoCalibrationOptions rational;
  rational.model = DistortionModel::kRational8;
  EXPECT_THROW(CalibrateCameraFrom(truth, views, rational), Error);
  Camera nan_start = truth;
  nan_start.mutable_params()[0] = std::nan("");
  EXPECT_THROW(CalibrateCameraFrom(nan_start, views, {}), Error);
}

TEST(MonoCalibrationTest, RejectsPlantedOutliersAndStaysAccurate) {
  const Camera truth = ExampleCamera();
  auto views = SyntheticViews(truth, 20, 0.2, 3);
  const std::vector<std::pair<int, int>> planted = {{1, 5}, {4, 30}, {9, 62}, {15, 0}};
  for (auto [v, i] : planted) views[v].image_points[i] += Eigen::Vector2d(6.0, -5.0);
  MonoCalibrationOptions o;
  const auto r = CalibrateCamera(views, truth.width(), truth.height(), o);
  for (auto [v, i] : planted) {
    const bool found = std::any_of(r.rejected_points.begin(), r.rejected_points.end(),
                                   [&](const RejectedPoint& p) { return p.view == v && p.point == i; });
    EXPECT_TRUE(found) << v << ":" << i;
  }
  EXPECT_LE(r.rejected_points.size(), planted.size() + 12);  // few good points lost
  EXPECT_NEAR(r.rms_px, 0.2 * std::sqrt(2.0), 0.05);
  EXPECT_NEAR(r.camera.fx(), truth.fx(), 4 * r.std_dev[0]);
  EXPECT_NEAR(r.camera.cy(), truth.cy(), 4 * r.std_dev[3]);
  EXPECT_TRUE(r.views[1].points_rejected >= 1);
}

TEST(MonoCalibrationTest, EstimatesBoardBow) {
  const Camera truth = ExampleCamera();
  const Eigen::Vector2d bow(-0.25, 0.15);  // mm, z into the board
  const BoardExtent extent{0, 160, 0, 120};
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 0.1);
  std::vector<ViewObservations> views;
  for (const Rigid3& pose : RandomTargetPoses(truth, kBoard, 25, 5)) {
    ViewObservations v;
    v.object_points = kBoard.Points();
    for (const auto& p : v.object_points) {
      const double xn = extent.Xn(p.x()), yn = extent.Yn(p.y());
      const Eigen::Vector3d bent(p.x(), p.y(), bow.x() * (1 - xn * xn) + bow.y() * (1 - yn * yn));
      v.image_points.push_back(truth.Project(pose * bent) + Eigen::Vector2d(noise(rng), noise(rng)));
    }
    views.push_back(v);
  }
  const auto flat = CalibrateCamera(views, truth.width(), truth.height(),
                                    MonoCalibrationOptions::OpenCVCompatible());
  const auto bowed = CalibrateCamera(views, truth.width(), truth.height(), MonoCalibrationOptions());
  EXPECT_NEAR(bowed.board_warp.x(), bow.x(), 4 * bowed.board_warp_std.x() + 0.01);
  EXPECT_NEAR(bowed.board_warp.y(), bow.y(), 4 * bowed.board_warp_std.y() + 0.01);
  EXPECT_LT(bowed.rms_px, flat.rms_px);
  EXPECT_LT(std::abs(bowed.camera.fx() - truth.fx()), std::abs(flat.camera.fx() - truth.fx()));
}

TEST(MonoCalibrationTest, TooFewViewsIsAnError) {
  const Camera truth = ExampleCamera();
  const auto views = SyntheticViews(truth, 2, 0.1, 6);
  EXPECT_THROW(CalibrateCamera(views, truth.width(), truth.height(), {}), Error);
}

// Real images: the same optimum as OpenCV on the same detections.
TEST(MonoCalibrationRealTest, MatchesOpenCVOnRealImages) {
  const std::string dir = std::string(FLEXVI_SHARED_DATA) + "/stereo-chessboard-9x7";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "no ../shared/data (real images); skipped";
  auto files = ExpandImageSet(dir + "/cam1_*.jpg");
  files.resize(30);
  const auto detections = DetectImageSet(files, kBoard, DetectorOptions());
  const auto views = ViewsFromDetections(kBoard, detections);
  ASSERT_GE(views.size(), 20u);
  ExpectSameAsOpenCV(views, detections[0].width, detections[0].height,
                     MonoCalibrationOptions::OpenCVCompatible(), "real");
  ExpectSolversAgree(views, detections[0].width, detections[0].height, {}, "real, default");
  ExpectSolversAgree(views, detections[0].width, detections[0].height, MonoCalibrationOptions::OpenCVCompatible(),
                     "real, opencv");
  // A physical fact: the board's bow is a fraction of a millimetre, not more.
  const auto r = CalibrateCamera(views, detections[0].width, detections[0].height, {});
  EXPECT_LT(r.board_warp.norm(), 1.5);
  EXPECT_LT(r.rms_px, 1.0);
}

}  // namespace
}  // namespace flexvi

namespace flexvi {
namespace {

// All 120 real images of camera 1, with the bow modelled: mrcal 2.2, an independent
// solver, estimates a bow of about -0.23 mm on these images, fx about 2620 and cy about
// 561 (../shared/notes/peer-figures.md); a flat-board fit gives fx about 2592, cy 614.
TEST(MonoCalibrationRealTest, BoardBowAgreesWithMrcal) {
  const std::string dir = std::string(FLEXVI_SHARED_DATA) + "/stereo-chessboard-9x7";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "no ../shared/data (real images); skipped";
  const auto detections = DetectImageSet(ExpandImageSet(dir + "/cam1_*.jpg"), kBoard, DetectorOptions());
  const auto views = ViewsFromDetections(kBoard, detections);
  ASSERT_GE(views.size(), 115u);
  MonoCalibrationOptions o;
  o.compute_std_dev = false;
  const auto r = CalibrateCamera(views, detections[0].width, detections[0].height, o);
  EXPECT_NEAR(r.board_warp.x(), -0.23, 0.05);
  EXPECT_NEAR(r.camera.fx(), 2620, 8);
  EXPECT_NEAR(r.camera.cy(), 561, 12);
  // Rejection removes a few percent of corners at most.
  EXPECT_LT(r.rejected_points.size(), 0.04 * views.size() * kBoard.NumPoints());
}

}  // namespace
}  // namespace flexvi

namespace flexvi {
namespace {

// Issue 9: the std dev a 12-image calibration reports must predict how much 12-image
// calibrations of the same camera scatter. The scatter is measured on disjoint 12-image
// subsets (several random partitions of all the camera's views, pooled: one partition's
// ten subsets alone would leave the scatter uncertain to +-24%); the prediction is the
// RMS std dev of one partition's subsets. Both within a factor 1.5 either way, for fx, fy,
// cx, cy of both cameras. The covariance figures (printed) fail this by 2-5x.
TEST(MonoCalibrationRealTest, StdDevPredictsScatterOfDisjointSubsets) {
  const std::string dir = std::string(FLEXVI_SHARED_DATA) + "/stereo-chessboard-9x7";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "no ../shared/data (real images); skipped";
  const int subset_size = 12, partitions = 6;
  for (const char* camera : {"cam1", "cam2"}) {
    const auto detections = DetectImageSet(ExpandImageSet(dir + "/" + camera + "_*.jpg"), kBoard, DetectorOptions());
    const auto views = ViewsFromDetections(kBoard, detections);
    ASSERT_GE(views.size(), 100u);
    const int w = detections[0].width, h = detections[0].height;
    const int per_partition = static_cast<int>(views.size()) / subset_size;
    std::array<double, 4> scatter_var{}, predicted_sq{}, covariance_sq{};
    std::mt19937 rng(77);
    for (int p = 0; p < partitions; ++p) {
      std::vector<int> order(views.size());
      for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
      std::shuffle(order.begin(), order.end(), rng);
      std::vector<std::array<double, 4>> estimates;
      for (int k = 0; k < per_partition; ++k) {
        std::vector<ViewObservations> subset;
        for (int i = 0; i < subset_size; ++i) subset.push_back(views[order[k * subset_size + i]]);
        MonoCalibrationOptions o;
        o.compute_std_dev = p == 0;  // the prediction from the first partition's subsets
        const auto r = CalibrateCamera(subset, w, h, o);
        estimates.push_back({r.camera.fx(), r.camera.fy(), r.camera.cx(), r.camera.cy()});
        if (p == 0) {
          for (int c = 0; c < 4; ++c) {
            ASSERT_EQ(r.std_dev_status[c], StdDevStatus::kEstimated);
            predicted_sq[c] += r.std_dev[c] * r.std_dev[c] / per_partition;
            covariance_sq[c] += r.std_dev_covariance[c] * r.std_dev_covariance[c] / per_partition;
          }
        }
      }
      for (int c = 0; c < 4; ++c) {
        double mean = 0, var = 0;
        for (const auto& e : estimates) mean += e[c] / estimates.size();
        for (const auto& e : estimates) var += (e[c] - mean) * (e[c] - mean) / (estimates.size() - 1);
        scatter_var[c] += var / partitions;
      }
    }
    for (int c = 0; c < 4; ++c) {
      const double scatter = std::sqrt(scatter_var[c]), predicted = std::sqrt(predicted_sq[c]);
      std::printf("%s %s: scatter of %d-view subsets %.2f px, std_dev %.2f (ratio %.2f), covariance %.2f (ratio %.2f)\n",
                  camera, IntrinsicNames()[c], subset_size, scatter, predicted, predicted / scatter,
                  std::sqrt(covariance_sq[c]), std::sqrt(covariance_sq[c]) / scatter);
      EXPECT_LT(predicted, 1.5 * scatter) << camera << " " << IntrinsicNames()[c];
      EXPECT_GT(predicted, scatter / 1.5) << camera << " " << IntrinsicNames()[c];
    }
  }
}

}  // namespace
}  // namespace flexvi
