#include "flexvi/synth/truth_comparison.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "flexvi/core/error.h"

namespace flexvi {
namespace {

// The set's true corners as a perfect detector would give them, named as rendered.
std::vector<ViewObservations> PerfectViews(const Camera& truth, const Pattern& pattern, const SynthSetOptions& o) {
  const auto poses = RandomTargetPoses(truth, pattern, o.num_views, o.seed, o.poses);
  const TargetRenderer renderer(truth, pattern);
  std::vector<ViewObservations> views;
  for (size_t v = 0; v < poses.size(); ++v) {
    char name[32];
    std::snprintf(name, sizeof(name), "set/img_%03zu.png", v);
    views.push_back({name, pattern.Points(), renderer.TruePoints(poses[v])});
  }
  return views;
}

// One corner moved 2 px off its truth: the comparison measures the detector's error,
// finds the rejected corner at 2 px, and the calibration stays on the truth.
TEST(TruthComparisonTest, MeasuresTheDetectorAndTheRejectedCornerAgainstTheTruth) {
  const Camera truth = ExampleCamera();
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  SynthSetOptions o;
  o.num_views = 12;
  std::vector<ViewObservations> views = PerfectViews(truth, pattern, o);
  // Numbered from the other end, as a detector may: compared in its own numbering.
  std::reverse(views[3].image_points.begin(), views[3].image_points.end());
  std::reverse(views[3].object_points.begin(), views[3].object_points.end());
  views[5].image_points[20] += Eigen::Vector2d(2.0, 0.0);
  const MonoCalibrationResult r = CalibrateCamera(views, truth.width(), truth.height(), {});
  const TruthComparison c = CompareWithTruth(truth, pattern, o, views, r);
  EXPECT_EQ(c.corners, 12 * 63);
  EXPECT_NEAR(c.detection_rms_px, 2.0 / std::sqrt(12.0 * 63), 1e-9);
  ASSERT_EQ(r.rejected_points.size(), 1u);
  EXPECT_NEAR(c.rejected_min_error_px, 2.0, 1e-9);
  EXPECT_NEAR(c.rejected_max_error_px, 2.0, 1e-9);
  EXPECT_LT(c.projection_max_px, 0.01);
  // The same views' true corners plus independent noise of the detector's RMS.
  EXPECT_NEAR(c.on_true_corners.rms_px, c.detection_rms_px, 0.3 * c.detection_rms_px);
  EXPECT_NEAR(c.on_true_corners.camera.fx(), truth.fx(), 2.0);
}

TEST(TruthComparisonTest, RefusesViewsThatAreNotOfTheRenderedSet) {
  const Camera truth = ExampleCamera();
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  SynthSetOptions o;
  o.num_views = 6;
  std::vector<ViewObservations> views = PerfectViews(truth, pattern, o);
  const MonoCalibrationResult r = CalibrateCamera(views, truth.width(), truth.height(), {});
  views[2].file = "elsewhere/photo.png";
  EXPECT_THROW(CompareWithTruth(truth, pattern, o, views, r), Error);
  views[2].file = "set/img_099.png";  // beyond the set's 6 views
  EXPECT_THROW(CompareWithTruth(truth, pattern, o, views, r), Error);
}

}  // namespace
}  // namespace flexvi
