#include "flexvi/target/detect.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/synth/render.h"

namespace fs = std::filesystem;

namespace flexvi {
namespace {

double MeanError(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += (a[i] - b[i]).norm();
  return sum / a.size();
}

TEST(PatternTest, ParsesAndRejects) {
  const Pattern p = Pattern::Parse("chessboard:9x7:20");
  EXPECT_EQ(p.columns, 9);
  EXPECT_EQ(p.rows, 7);
  EXPECT_DOUBLE_EQ(p.spacing, 20.0);
  EXPECT_EQ(p.unit, "mm");
  EXPECT_EQ(Pattern::Parse("acircles:4x11:0.015m").unit, "m");
  EXPECT_EQ(p.NeighbourPairs().size(), static_cast<size_t>(8 * 7 + 9 * 6));
  for (const char* bad : {"chessboard:9x7", "chess:9x7:20", "chessboard:1x7:20", "chessboard:9x7:-2"})
    EXPECT_THROW(Pattern::Parse(bad), Error) << bad;
}

// Detected corners sit on the rendered truth, in canonical order, also when the board
// is turned by 180 degrees (the detector may number it from the other end).
TEST(DetectTest, ChessboardCornersMatchTruthInCanonicalOrder) {
  const Camera camera = ExampleCamera();
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  const TargetRenderer renderer(camera, pattern);
  const Rigid3 upright = RandomTargetPoses(camera, pattern, 1, 5)[0];
  // The same board turned by 180 degrees about its centre (in its own plane).
  const Eigen::Vector3d centre(4 * 20.0, 3 * 20.0, 0);
  const Rigid3 turn = Rigid3(Eigen::Matrix3d(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ())), centre) *
                      Rigid3(Eigen::Matrix3d::Identity(), -centre);
  for (bool turned : {false, true}) {
    const Rigid3 pose = turned ? upright * turn : upright;
    const cv::Mat image = renderer.Render(pose, 0.7, 2.0, 11);
    for (bool sector : {false, true}) {
      DetectorOptions options;
      options.sector_based = sector;
      const Detection d = DetectInImage(image, pattern, options);
      ASSERT_TRUE(d.found) << d.reason;
      std::vector<Eigen::Vector2d> truth = renderer.TruePoints(pose);
      // Canonical order is fixed by the image: the turned board's point 0 is its last.
      if (turned) std::reverse(truth.begin(), truth.end());
      // Measured: classic (with symmetry refinement) 0.010 px; the sector detector 0.08 to
      // 0.12 px, moving by 0.03 px with sub-grey-level changes of the rendered image.
      EXPECT_LT(MeanError(d.points, truth), sector ? 0.15 : 0.03) << "turned=" << turned << " sector=" << sector;
      EXPECT_LT(d.points.front().x(), d.points.back().x());
    }
  }
}

// Point-symmetry refinement (the default) against cornerSubPix alone, on rendered boards
// with blur, noise and tilts up to 50 degrees: the truth is where the board projects.
TEST(DetectTest, SymmetricRefinementBeatsCornerSubPixOnRenderedBoards) {
  const Camera camera = ExampleCamera();
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  const TargetRenderer renderer(camera, pattern);
  PoseSamplingOptions po;
  po.max_tilt_deg = 50;
  double symmetric = 0, subpix = 0;
  const auto poses = RandomTargetPoses(camera, pattern, 6, 17, po);
  for (size_t k = 0; k < poses.size(); ++k) {
    const cv::Mat image = renderer.Render(poses[k], 1.0, 2.0, 100 + k);
    const auto truth = renderer.TruePoints(poses[k]);
    DetectorOptions with, without;
    without.symmetric_refinement = false;
    const Detection a = DetectInImage(image, pattern, with), b = DetectInImage(image, pattern, without);
    ASSERT_TRUE(a.found && b.found) << "pose " << k;
    symmetric += MeanError(a.points, truth) / poses.size();
    subpix += MeanError(b.points, truth) / poses.size();
  }
  RecordProperty("symmetric_px", std::to_string(symmetric));
  RecordProperty("subpix_px", std::to_string(subpix));
  // Measured: 0.016 px against 0.039 px.
  EXPECT_LT(symmetric, 0.6 * subpix) << "symmetric " << symmetric << " px, cornerSubPix " << subpix << " px";
  EXPECT_LT(symmetric, 0.03);
}

TEST(DetectTest, CircleGridsMatchTruth) {
  const Camera camera = ExampleCamera();
  for (const char* spec : {"circles:7x5:25", "acircles:4x9:15"}) {
    const Pattern pattern = Pattern::Parse(spec);
    const TargetRenderer renderer(camera, pattern);
    PoseSamplingOptions po;
    po.max_tilt_deg = 20;
    const Rigid3 pose = RandomTargetPoses(camera, pattern, 1, 3, po)[0];
    const Detection d = DetectInImage(renderer.Render(pose, 0.7, 1.0, 1), pattern, {});
    ASSERT_TRUE(d.found) << spec;
    std::vector<Eigen::Vector2d> truth = renderer.TruePoints(pose);
    if (pattern.kind == PatternKind::kCirclesAsymmetric && MeanError(d.points, truth) > 5)
      std::reverse(truth.begin(), truth.end());  // OpenCV's own numbering of acircles
    // Circle centres are biased by perspective (an ellipse's centre is not the projected
    // centre), so the tolerance is looser than for corners.
    EXPECT_LT(MeanError(d.points, truth), 0.3) << spec;
  }
}

TEST(DetectTest, ImageSetIsCachedAndReportsMissingTargets) {
  const fs::path dir = fs::temp_directory_path() / ("flexvi_detect_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const Camera camera = ExampleCamera();
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  SynthSetOptions so;
  so.num_views = 4;
  WriteSyntheticCameraSet((dir / "set").string(), camera, pattern, so);
  cv::imwrite((dir / "set" / "blank.png").string(), cv::Mat(1024, 1360, CV_8U, cv::Scalar(128)));
  DetectorOptions options;
  options.cache_dir = (dir / "cache").string();
  const auto files = ExpandImageSet((dir / "set" / "*.png").string());
  ASSERT_EQ(files.size(), 5u);
  const auto first = DetectImageSet(files, pattern, options);
  const auto second = DetectImageSet(files, pattern, options);
  int found = 0;
  for (size_t i = 0; i < files.size(); ++i) {
    EXPECT_FALSE(first[i].from_cache);
    EXPECT_TRUE(second[i].from_cache);
    EXPECT_EQ(first[i].found, second[i].found);
    ASSERT_EQ(first[i].points.size(), second[i].points.size());
    for (size_t k = 0; k < first[i].points.size(); ++k)
      EXPECT_EQ(first[i].points[k], second[i].points[k]);
    found += first[i].found;
  }
  EXPECT_EQ(found, 4);
  EXPECT_FALSE(first[0].found);  // blank.png sorts first
  EXPECT_FALSE(first[0].reason.empty());
  // A corrupt image is an error, not a silent skip.
  WriteFileAtomically((dir / "set" / "corrupt.png").string(), "not a png");
  EXPECT_THROW(DetectImageSet(ExpandImageSet((dir / "set" / "*.png").string()), pattern, options), Error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace flexvi
