// The stages of CalibrateCamera one by one, against the synthetic truth they must recover
// or numbers worked out by hand.
#include "flexvi/calib/mono_stages.h"

#include <gtest/gtest.h>

#include <random>

#include "flexvi/core/error.h"
#include "flexvi/synth/projected_views.h"
#include "flexvi/testing/error_of.h"

namespace flexvi {
namespace {

using mono_stages::CheckViews;
using mono_stages::ClosedFormStart;
using mono_stages::FlagViews;
using mono_stages::ReportViews;
using mono_stages::SolveAndRejectCorners;
using mono_stages::SolverState;

const Pattern kBoard = Pattern::Parse("chessboard:9x7:20");

// Views of the 9 x 7 board through ExampleCamera with noise uniform in +-`half_width_px`
// per coordinate (bounded: sigma = half_width / sqrt(3), no corner beyond
// sqrt(2) half_width, so none is an outlier at 4 sigma), view v's noise times scale[v].
struct Synthetic {
  Camera camera = ExampleCamera();
  std::vector<Rigid3> poses;
  std::vector<ViewObservations> views;
};
Synthetic UniformNoiseViews(int count, double half_width_px, const std::vector<double>& scale = {}) {
  Synthetic s;
  s.poses = RandomTargetPoses(s.camera, kBoard, count, 3);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-half_width_px, half_width_px);
  for (size_t v = 0; v < s.poses.size(); ++v) {
    ViewObservations view{"view" + std::to_string(v), kBoard.Points(), {}};
    const double k = v < scale.size() ? scale[v] : 1.0;
    for (const auto& p : view.object_points)
      view.image_points.push_back(s.camera.Project(s.poses[v] * p) + k * Eigen::Vector2d(u(rng), u(rng)));
    s.views.push_back(view);
  }
  return s;
}

using testing::ErrorOf;

// Each bad input gives one line, the one CalibrateCamera gives.
TEST(MonoStagesTest, CheckViewsGivesOneLineErrors) {
  const auto good = ProjectedViews(ExampleCamera(), kBoard, 4, 0.1, 1);
  const BoardExtent extent = CheckViews(good, 1360, 1024);
  EXPECT_EQ(extent.x_min, 0);
  EXPECT_EQ(extent.x_max, 160);
  EXPECT_EQ(extent.y_min, 0);
  EXPECT_EQ(extent.y_max, 120);
  struct Case {
    std::vector<ViewObservations> views;
    int width;
    std::string error;
  };
  std::vector<Case> cases;
  cases.push_back({good, 0, "image size is unknown or zero"});
  cases.push_back({{good[0], good[1]}, 1360,
                   "only 2 views with the target found; calibration needs at least 3 (take more images showing "
                   "the whole target)"});
  auto few = good;
  few[2].file = "b.png";
  few[2].object_points.resize(3);
  few[2].image_points.resize(3);
  cases.push_back({few, 1360, "view 'b.png' has fewer than 4 points or mismatched point lists"});
  auto mismatched = good;
  mismatched[1].file = "c.png";
  mismatched[1].image_points.pop_back();
  cases.push_back({mismatched, 1360, "view 'c.png' has fewer than 4 points or mismatched point lists"});
  auto nan = good;
  nan[3].file = "d.png";
  nan[3].image_points[7].y() = std::nan("");
  cases.push_back({nan, 1360, "view 'd.png' has a NaN or infinite image point"});
  auto bent = good;
  bent[0].object_points[5].z() = 0.5;
  cases.push_back({bent, 1360, "target points must be planar (z = 0)"});
  auto line = good;  // the board's first row only
  for (auto& v : line) {
    v.object_points.resize(9);
    v.image_points.resize(9);
  }
  cases.push_back({line, 1360, "target points are collinear: check the pattern"});
  for (const Case& c : cases) {
    const std::string stage = ErrorOf([&] { CheckViews(c.views, c.width, 1024); });
    EXPECT_EQ(stage, c.error);
    EXPECT_EQ(stage.find('\n'), std::string::npos);
    EXPECT_EQ(ErrorOf([&] { CalibrateCamera(c.views, c.width, 1024, {}); }), c.error);
  }
}

// Zhang's closed form (no distortion) and IPPE's poses are a start within a few per cent of
// the truth, though the truth has k1 = -0.15, k3 = -1.2.
TEST(MonoStagesTest, ClosedFormStartIsNearTheTruth) {
  const Synthetic s = UniformNoiseViews(15, 0.3);
  const MonoCalibrationOptions o;
  const SolverState start = ClosedFormStart(s.views, 1360, 1024, o);
  // Measured: fx 0.44 % and fy 0.71 % below the truth.
  EXPECT_NEAR(start.intrinsics[0] / s.camera.fx(), 1.0, 0.02);
  EXPECT_NEAR(start.intrinsics[1] / s.camera.fy(), 1.0, 0.02);
  // initCameraMatrix2D puts the principal point at the image centre, (w - 1) / 2 and (h - 1) / 2.
  EXPECT_DOUBLE_EQ(start.intrinsics[2], 679.5);
  EXPECT_DOUBLE_EQ(start.intrinsics[3], 511.5);
  for (int i = 4; i < kNumIntrinsics; ++i) EXPECT_EQ(start.intrinsics[i], 0.0) << i;
  EXPECT_EQ(start.warp[0], 0.0);
  ASSERT_EQ(start.poses.size(), 15u);
  for (size_t v = 0; v < s.poses.size(); ++v) {
    const auto& p = start.poses[v];
    const Rigid3 pose = Rigid3::FromAxisAngle(Eigen::Vector3d(p[0], p[1], p[2]), Eigen::Vector3d(p[3], p[4], p[5]));
    // Measured: 0.18 to 0.61 degrees, 0.30 to 0.71 % of the distance.
    EXPECT_LT(RotationAngleBetween(pose, s.poses[v]), 1.0 * M_PI / 180) << v;
    EXPECT_LT(TranslationDistance(pose, s.poses[v]), 0.015 * s.poses[v].translation().norm()) << v;
    EXPECT_EQ(start.active[v], std::vector<char>(63, 1));
  }
  MonoCalibrationOptions fixed;
  fixed.fix_aspect_ratio = true;
  fixed.aspect_ratio = 1.25;
  const SolverState f = ClosedFormStart(s.views, 1360, 1024, fixed);
  EXPECT_EQ(f.intrinsics[0], 1.25 * f.intrinsics[1]);
}

// The first round finds the 60 px outlier (which inflates sigma beyond the 2 px ones), the
// second the 2 px ones, the third none and stops: exactly the planted corners, in three
// solves; fewer rounds where max_outlier_rounds says so.
TEST(MonoStagesTest, RejectionRoundsRemoveExactlyThePlantedCornersAndStop) {
  Synthetic s = UniformNoiseViews(12, 0.3);
  // Measured residuals when rejected: 58.5 px, then 1.96, 1.65 and 1.82 px.
  s.views[2].image_points[40] += Eigen::Vector2d(60, 0);
  const std::vector<std::pair<int, int>> small = {{0, 3}, {5, 62}, {9, 31}};
  for (auto [v, i] : small) s.views[v].image_points[i] += Eigen::Vector2d(1.6, -1.2);
  MonoCalibrationOptions o;
  o.compute_std_dev = false;
  const BoardExtent extent = CheckViews(s.views, 1360, 1024);
  SolverState state = ClosedFormStart(s.views, 1360, 1024, o);
  MonoCalibrationResult r;
  const auto residuals = SolveAndRejectCorners(s.views, o, extent, &state, &r);
  EXPECT_EQ(r.solves, 3);
  EXPECT_TRUE(r.converged);
  ASSERT_EQ(r.rejected_points.size(), 4u);
  EXPECT_EQ(r.rejected_points[0].view, 2);
  EXPECT_EQ(r.rejected_points[0].point, 40);
  EXPECT_GT(r.rejected_points[0].residual_px, 50);
  for (size_t k = 0; k < small.size(); ++k) {
    EXPECT_EQ(r.rejected_points[k + 1].view, small[k].first);
    EXPECT_EQ(r.rejected_points[k + 1].point, small[k].second);
    EXPECT_NEAR(r.rejected_points[k + 1].residual_px, 2.0, 0.5);
  }
  int active = 0;
  for (const auto& a : state.active) active += std::count(a.begin(), a.end(), 1);
  EXPECT_EQ(active, 12 * 63 - 4);
  // Residuals of every point, the rejected too, at the final state.
  ASSERT_EQ(residuals.size(), 12u);
  EXPECT_NEAR(residuals[2][40].norm(), 60, 1);
  EXPECT_LT(residuals[0][0].norm(), 0.5);
  for (int rounds : {0, 1}) {
    MonoCalibrationOptions limited = o;
    limited.max_outlier_rounds = rounds;
    SolverState st = ClosedFormStart(s.views, 1360, 1024, limited);
    MonoCalibrationResult lr;
    SolveAndRejectCorners(s.views, limited, extent, &st, &lr);
    EXPECT_EQ(lr.solves, rounds + 1);
    EXPECT_EQ(lr.rejected_points.size(), rounds == 0 ? 0u : 1u);
  }
  MonoCalibrationOptions off = o;
  off.outlier_sigmas = 0;
  SolverState st = ClosedFormStart(s.views, 1360, 1024, off);
  MonoCalibrationResult lr;
  SolveAndRejectCorners(s.views, off, extent, &st, &lr);
  EXPECT_EQ(lr.solves, 1);
  EXPECT_TRUE(lr.rejected_points.empty());
}

// Per-view RMS over the points used, by hand.
TEST(MonoStagesTest, ReportViewsByHand) {
  std::vector<ViewObservations> views(2);
  views[0].file = "a";
  views[1].file = "b";
  SolverState s;
  s.poses = {{0, 0, 0, 1, 2, 3}, {0, 0, M_PI / 2, 0, 0, 100}};
  s.active = {{1, 1, 0}, {1, 1, 1, 1}};
  const std::vector<std::vector<Eigen::Vector2d>> residuals = {
      {{3, 4}, {0, 0}, {100, 0}},  // 25 + 0 over 2 points; the rejected one left out
      {{1, 0}, {0, 1}, {1, 1}, {0, 0}}};  // 4 over 4
  MonoCalibrationResult r;
  EXPECT_DOUBLE_EQ(ReportViews(views, s, residuals, &r), 29.0);
  ASSERT_EQ(r.views.size(), 2u);
  EXPECT_EQ(r.views[0].file, "a");
  EXPECT_DOUBLE_EQ(r.views[0].rms_px, std::sqrt(12.5));
  EXPECT_EQ(r.views[0].points_used, 2);
  EXPECT_EQ(r.views[0].points_rejected, 1);
  EXPECT_DOUBLE_EQ(r.views[1].rms_px, 1.0);
  EXPECT_EQ(r.views[1].points_rejected, 0);
  EXPECT_DOUBLE_EQ(r.rms_px, std::sqrt(29.0 / 6));
  EXPECT_EQ(r.points_used, 6);
  EXPECT_EQ(r.views[0].T_camera_target.translation(), Eigen::Vector3d(1, 2, 3));
  EXPECT_NEAR((r.views[1].T_camera_target * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(0, 1, 100)).norm(), 0, 1e-12);
}

TEST(MonoStagesTest, FlagViewsAboveTheMedianByHand) {
  std::vector<ViewReport> views(5);
  const double rms[] = {0.10, 0.12, 0.11, 0.50, 0.13};
  for (int v = 0; v < 5; ++v) views[v].rms_px = rms[v];
  FlagViews(3.0, &views);
  for (int v = 0; v < 5; ++v) EXPECT_EQ(views[v].flagged, v == 3) << v;
  EXPECT_EQ(views[3].flag_reason, "RMS 0.500 px is 4.2x the median view's 0.120 px");
  // An even count: the upper median (0.3), 0.7 is below 3 x 0.3 but above 2 x 0.3.
  std::vector<ViewReport> four(4);
  const double rms4[] = {0.7, 0.1, 0.3, 0.2};
  for (int v = 0; v < 4; ++v) four[v].rms_px = rms4[v];
  FlagViews(3.0, &four);
  for (const auto& r : four) EXPECT_FALSE(r.flagged);
  FlagViews(2.0, &four);
  for (int v = 0; v < 4; ++v) EXPECT_EQ(four[v].flagged, v == 0) << v;
}

// The stages in a row, one view's errors scaled up 5x: that view alone is flagged.
TEST(MonoStagesTest, FlagsExactlyTheViewWhoseErrorsAreScaledUp) {
  std::vector<double> scale(12, 1.0);
  scale[6] = 5.0;
  const Synthetic s = UniformNoiseViews(12, 0.3, scale);
  MonoCalibrationOptions o;
  o.outlier_sigmas = 0;  // the scaled view's corners stay
  o.compute_std_dev = false;
  const BoardExtent extent = CheckViews(s.views, 1360, 1024);
  SolverState state = ClosedFormStart(s.views, 1360, 1024, o);
  MonoCalibrationResult r;
  const auto residuals = SolveAndRejectCorners(s.views, o, extent, &state, &r);
  ReportViews(s.views, state, residuals, &r);
  FlagViews(o.flag_view_factor, &r.views);
  for (int v = 0; v < 12; ++v) EXPECT_EQ(r.views[v].flagged, v == 6) << v << " rms " << r.views[v].rms_px;
  // Uniform noise of +-0.3 px: 0.245 px RMS over both coordinates; the scaled view 5x that
  // (less the part its own pose absorbs: measured 1.04 px, the others 0.22 to 0.27 px).
  EXPECT_NEAR(r.views[0].rms_px, 0.245, 0.05);
  EXPECT_GT(r.views[6].rms_px, 4 * 0.245);
  EXPECT_LT(r.views[6].rms_px, 5 * 0.245);
  // CalibrateCamera runs the same stages.
  const MonoCalibrationResult whole = CalibrateCamera(s.views, 1360, 1024, o);
  EXPECT_EQ(whole.rms_px, r.rms_px);
  for (int v = 0; v < 12; ++v) EXPECT_EQ(whole.views[v].flag_reason, r.views[v].flag_reason);
}

}  // namespace
}  // namespace flexvi
