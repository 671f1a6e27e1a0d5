#include "flexvi/calib/projection_uncertainty.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "flexvi/synth/projected_views.h"

namespace flexvi {
namespace {

const Pattern kBoard = Pattern::Parse("chessboard:9x7:20");

// A perturbation that only moves cx by +-s (the poses unchanged) moves every pixel by s in
// x at any distance: the map is s everywhere.
TEST(ProjectionUncertainty, PrincipalPointShiftAlone) {
  const Camera cam(640, 480, DistortionModel::kOpenCV5, {500, 500, 320, 240, 0, 0, 0, 0, 0});
  const std::vector<Rigid3> poses = {Rigid3::FromAxisAngle({0.1, 0.2, 0}, {-50, -40, 500}),
                                     Rigid3::FromAxisAngle({-0.2, 0.1, 0.1}, {-30, -60, 700})};
  const CalibrationThroughBoards base{cam, poses, {}};
  std::vector<CalibrationThroughBoards> samples;
  for (double s : {-0.5, 0.5, -0.5, 0.5}) {
    auto p = cam.params();
    p[2] += s;
    samples.push_back({Camera(640, 480, DistortionModel::kOpenCV5, p), poses, {}});
  }
  for (const bool inf : {false, true}) {
    const auto m = EmpiricalProjectionUncertainty(base, samples, 600, inf, 8, 6);
    for (double v : m.std_dev_px) EXPECT_NEAR(v, 0.5 * std::sqrt(4.0 / 3.0), 1e-9);  // n - 1
  }
  // A board present with weight 0 does not count: moving its pose changes nothing.
  samples[0].T_camera_board[1] = Rigid3::FromAxisAngle({0, 0, 0.3}, {0, 0, 900});
  samples[0].weights = {1, 0};
  const Eigen::Vector2d q = ProjectThroughBoards(base, samples[0], {10, 20, 600}, false);
  EXPECT_NEAR((q - cam.Project({10, 20, 600})).x(), -0.5, 1e-9);
  EXPECT_NEAR((q - cam.Project({10, 20, 600})).y(), 0.0, 1e-9);
}

// The mean motion summed once over the boards carries points and directions as the mean
// of each board's motion applied to the point (the definition, board by board), weights
// and absent boards included.
TEST(ProjectionUncertainty, MeanMotionEqualsTheMeanOverBoards) {
  const Camera cam = ExampleCamera();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Rigid3> base_poses, perturbed_poses;
  std::vector<double> weights;
  for (int i = 0; i < 12; ++i) {
    base_poses.push_back(Rigid3::FromAxisAngle({0.4 * u(rng), 0.4 * u(rng), 0.4 * u(rng)},
                                               {100 * u(rng), 100 * u(rng), 600 + 100 * u(rng)}));
    perturbed_poses.push_back(Rigid3::FromAxisAngle({0.01 * u(rng), 0.01 * u(rng), 0.01 * u(rng)}, {u(rng), u(rng), u(rng)}) *
                              base_poses.back());
    weights.push_back(i % 4 == 0 ? 0.0 : 1.0 + (i % 3));
  }
  const CalibrationThroughBoards base{cam, base_poses, {}};
  const CalibrationThroughBoards perturbed{cam, perturbed_poses, weights};
  for (const bool inf : {false, true})
    for (const Eigen::Vector3d p : {Eigen::Vector3d(10, 20, 600), Eigen::Vector3d(-150, 90, 1500)}) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      double total = 0;
      for (size_t i = 0; i < base_poses.size(); ++i) {
        const Rigid3 motion = perturbed_poses[i] * base_poses[i].Inverse();
        sum += weights[i] * (inf ? Eigen::Vector3d(motion.RotationMatrix() * p) : Eigen::Vector3d(motion * p));
        total += weights[i];
      }
      const Eigen::Vector2d expected = cam.Project(sum / total);
      EXPECT_LT((ProjectThroughBoards(base, perturbed, p, inf) - expected).norm(), 1e-9) << inf;
    }
}

// Held-out truth: the same boards (true poses) re-drawn with independent corner noise many
// times, each draw calibrated; the actual spread of the pixel a draw projects a fixed point
// to (the point at distance d along a cell's ray of the true camera, carried through the
// draw's boards as mrcal does) against the map one calibration predicts, for the covariance
// and the bootstrap.
TEST(ProjectionUncertainty, MapPredictsTheSpreadOverNoiseDraws) {
  const Camera truth = ExampleCamera();
  const int views = 30, draws = 150, seed = 5;
  const double noise_px = 0.3;
  const auto exact = ProjectedViews(truth, kBoard, views, 0.0, seed);
  const auto true_poses = RandomTargetPoses(truth, kBoard, views, seed);
  ASSERT_EQ(true_poses.size(), exact.size());
  auto noisy = [&](int draw) {
    auto v = exact;
    std::mt19937 rng(1000 + draw);
    std::normal_distribution<double> noise(0, noise_px);
    for (auto& view : v)
      for (auto& p : view.image_points) p += Eigen::Vector2d(noise(rng), noise(rng));
    return v;
  };
  MonoCalibrationOptions o;
  o.outlier_sigmas = 0;  // every draw keeps every corner
  ProjectionUncertaintyOptions mo;
  mo.grid_columns = 8;
  const double d = 500;  // inside the boards' 450..900
  mo.distances = {d};
  mo.at_boards_distance = false;
  const int cols = 8, rows = 6;

  // The actual spread.
  MonoCalibrationOptions plain = o;
  plain.compute_std_dev = false;
  const CalibrationThroughBoards base{truth, true_poses, {}};
  std::vector<CalibrationThroughBoards> solved;
  for (int k = 0; k < draws; ++k) {
    const auto r = CalibrateCamera(noisy(k), truth.width(), truth.height(), plain);
    CalibrationThroughBoards c{r.camera, {}, {}};
    for (const auto& v : r.views) c.T_camera_board.push_back(v.T_camera_target);
    solved.push_back(std::move(c));
  }
  const auto actual_near = EmpiricalProjectionUncertainty(base, solved, d, false, cols, rows);
  const auto actual_far = EmpiricalProjectionUncertainty(base, solved, 0, true, cols, rows);

  // The predictions of one calibration (draw 10000, not among the draws above).
  const auto one = noisy(10000);
  for (const StdDevMethod method : {StdDevMethod::kCovariance, StdDevMethod::kBootstrap}) {
    MonoCalibrationOptions oo = o;
    oo.std_dev_options.method = method;
    const auto r = CalibrateCamera(one, truth.width(), truth.height(), oo);
    const ProjectionUncertainty u = CameraProjectionUncertainty(r, one, oo, mo);
    ASSERT_TRUE(u.computed) << u.reason;
    ASSERT_EQ(u.maps.size(), 2u);
    EXPECT_EQ(u.maps[0].label, "requested");
    EXPECT_TRUE(u.maps[1].at_infinity);
    for (int m = 0; m < 2; ++m) {
      const auto& actual = m == 0 ? actual_near : actual_far;
      double lo = 1e9, hi = 0, sum_log = 0;
      int n = 0;
      for (int i = 0; i < cols * rows; ++i) {
        ASSERT_TRUE(std::isfinite(u.maps[m].std_dev_px[i]) && std::isfinite(actual.std_dev_px[i]));
        const double ratio = u.maps[m].std_dev_px[i] / actual.std_dev_px[i];
        lo = std::min(lo, ratio), hi = std::max(hi, ratio), sum_log += std::log(ratio), ++n;
      }
      std::printf("%s, %s: predicted / actual spread over %d draws: %.3f .. %.3f (geometric mean %.3f); "
                  "actual %.4f .. %.4f px\n",
                  StdDevMethodName(method), m == 0 ? "500 mm" : "infinity", draws, lo, hi, std::exp(sum_log / n),
                  *std::min_element(actual.std_dev_px.begin(), actual.std_dev_px.end()),
                  *std::max_element(actual.std_dev_px.begin(), actual.std_dev_px.end()));
      // Measured: covariance 0.92 .. 1.13 (geometric mean 0.98, 1.01); bootstrap (100
      // resamples, the default) 0.72 .. 1.37 (0.89, 0.88), with 400 resamples 0.74 .. 1.33
      // (0.95, 0.94): the bootstrap's map, estimated from one set's 30 views, is right on
      // the whole and off by up to a third in some cells.
      const bool cov = method == StdDevMethod::kCovariance;
      EXPECT_GT(lo, cov ? 0.8 : 0.6) << StdDevMethodName(method) << " map " << m;
      EXPECT_LT(hi, cov ? 1.2 : 1.5) << StdDevMethodName(method) << " map " << m;
      EXPECT_NEAR(std::exp(sum_log / n), 1.0, cov ? 0.1 : 0.2) << StdDevMethodName(method) << " map " << m;
    }
  }
}

TEST(ProjectionUncertainty, NotComputedWithoutStdDevs) {
  const Camera truth = ExampleCamera();
  const auto v = ProjectedViews(truth, kBoard, 10, 0.2, 3);
  MonoCalibrationOptions o;
  o.compute_std_dev = false;
  const auto r = CalibrateCamera(v, truth.width(), truth.height(), o);
  const auto u = CameraProjectionUncertainty(r, v, o, {});
  EXPECT_FALSE(u.computed);
  EXPECT_EQ(u.reason, "std devs not computed");
  EXPECT_TRUE(u.maps.empty());
}

}  // namespace
}  // namespace flexvi
