// Residuals by board point: against the truth of projected views, an offset injected at
// chosen board points, and OpenCV's projectPoints for the residuals themselves.
#include "flexvi/calib/board_point_residuals.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>

#include "flexvi/synth/projected_views.h"
#include "flexvi/synth/render.h"

namespace flexvi {
namespace {

const Pattern kBoard = Pattern::Parse("chessboard:9x7:20");

MonoCalibrationOptions Options(bool reject) {
  MonoCalibrationOptions o;
  o.std_dev_options.method = StdDevMethod::kCovariance;
  if (!reject) o.outlier_sigmas = 0;
  return o;
}

// Views whose observed corners at `points` are moved by `offset_px` in every view.
std::vector<ViewObservations> OffsetViews(const std::vector<int>& points, const Eigen::Vector2d& offset_px) {
  auto views = ProjectedViews(ExampleCamera(), kBoard, 40, 0.2, 7);
  for (auto& v : views)
    for (int p : points) v.image_points[p] += offset_px;
  return views;
}

TEST(BoardPointResidualsTest, RightModelNoWarningsAndMeansWithinNoise) {
  const auto views = ProjectedViews(ExampleCamera(), kBoard, 40, 0.2, 5);
  const auto cal = CalibrateCamera(views, 1360, 1024, Options(true));
  const auto s = SummariseBoardPoints(cal, views, CameraCornerResiduals(cal, views));
  ASSERT_EQ(s.points.size(), 63u);
  EXPECT_TRUE(s.warnings.empty()) << s.warnings[0];
  int beyond_3 = 0;
  for (const auto& p : s.points) {
    EXPECT_EQ(p.views, 40);
    beyond_3 += p.mean_sigmas > 3.5;
  }
  EXPECT_LE(beyond_3, 4);
  // Noise 0.2 px a coordinate: residual vectors of about 0.2 * sqrt(2) px, less the fit's share.
  EXPECT_NEAR(s.median_rms_px, 0.2 * std::sqrt(2.0), 0.05);
  // Row-major numbering: point 8 is the end of the first row, 54 the start of the last.
  EXPECT_EQ(s.points[8].board_xy, kBoard.Points()[8].head<2>());
  EXPECT_EQ(s.points[54].board_xy, kBoard.Points()[54].head<2>());
}

TEST(BoardPointResidualsTest, AnOffsetAtTwoPointsIsFoundThereInTheImageAndOnTheBoard) {
  const Eigen::Vector2d offset(0.3, -0.25);
  const auto views = OffsetViews({8, 54}, offset);
  const auto cal = CalibrateCamera(views, 1360, 1024, Options(false));
  const auto s = SummariseBoardPoints(cal, views, CameraCornerResiduals(cal, views));
  for (int p : {8, 54}) {
    // Residual = predicted - observed: the observation moved by +offset, of which the fit
    // takes up a part (measured: 27%) by bending the lens model and the board's bow.
    const double along = -s.points[p].mean_px.dot(offset) / offset.squaredNorm();
    EXPECT_GT(along, 0.5) << p;
    EXPECT_LT(along, 1.05) << p;
    EXPECT_LT((s.points[p].mean_px + along * offset).norm(), 0.05) << p;  // in the offset's direction
    EXPECT_GT(s.points[p].mean_sigmas, 5) << p;
    // On the board: about offset / (pixels per mm), pixels per mm = fx / distance ~ 2600 / 700.
    EXPECT_GT(s.points[p].mean_board.norm(), 0.03) << p;
    EXPECT_LT(s.points[p].mean_board.norm(), 0.3) << p;
  }
  ASSERT_EQ(s.warnings.size(), 1u);
  EXPECT_NE(s.warnings[0].find("2 of 63 board points have a mean residual beyond 5 standard errors (points "),
            std::string::npos)
      << s.warnings[0];
  EXPECT_TRUE(s.warnings[0].find("points 8 and 54:") != std::string::npos ||
              s.warnings[0].find("points 54 and 8:") != std::string::npos)
      << s.warnings[0];
}

TEST(BoardPointResidualsTest, RejectionsOnTheSamePointsAreAModelProblem) {
  const auto views = OffsetViews({8, 54}, Eigen::Vector2d(1.2, -1.0));
  const auto cal = CalibrateCamera(views, 1360, 1024, Options(true));
  ASSERT_GE(cal.rejected_points.size(), 40u);
  const auto s = SummariseBoardPoints(cal, views, CameraCornerResiduals(cal, views));
  EXPECT_GT(s.points[8].rejected, 20);
  EXPECT_GT(s.points[54].rejected, 20);
  for (const auto& w : s.warnings) std::printf("warning: %s\n", w.c_str());
  ASSERT_EQ(s.warnings.size(), 2u);
  EXPECT_EQ(s.warnings[0].rfind("board points 8 and 54 rejected in ", 0), 0u) << s.warnings[0];
  EXPECT_NE(s.warnings[0].find("a model problem (the lens model or the board's shape), not outliers"),
            std::string::npos);
}

TEST(BoardPointResidualsTest, ResidualsAreOpenCvsProjectionMinusTheCorners) {
  const auto views = ProjectedViews(ExampleCamera(), kBoard, 12, 0.3, 9);
  MonoCalibrationOptions o = Options(false);
  o.estimate_board_warp = false;
  const auto cal = CalibrateCamera(views, 1360, 1024, o);
  const auto residuals = CameraCornerResiduals(cal, views).residuals;
  cv::Mat K(3, 3, CV_64F), dist(1, 5, CV_64F);
  const Eigen::Matrix3d M = cal.camera.CameraMatrix();
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) K.at<double>(a, b) = M(a, b);
  const auto d = cal.camera.Distortion();
  for (int i = 0; i < 5; ++i) dist.at<double>(i) = d[i];
  for (size_t v = 0; v < views.size(); ++v) {
    std::vector<cv::Point3d> object;
    for (const auto& p : views[v].object_points) object.emplace_back(p.x(), p.y(), p.z());
    const Eigen::Vector3d rv = cal.views[v].T_camera_target.AxisAngle(), t = cal.views[v].T_camera_target.translation();
    std::vector<cv::Point2d> projected;
    cv::projectPoints(object, cv::Vec3d(rv.x(), rv.y(), rv.z()), cv::Vec3d(t.x(), t.y(), t.z()), K, dist, projected);
    for (size_t k = 0; k < object.size(); ++k) {
      EXPECT_NEAR(residuals[v][k].x(), projected[k].x - views[v].image_points[k].x(), 1e-6);
      EXPECT_NEAR(residuals[v][k].y(), projected[k].y - views[v].image_points[k].y(), 1e-6);
    }
  }
}

}  // namespace
}  // namespace flexvi
