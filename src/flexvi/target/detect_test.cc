#include "flexvi/target/detect.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/synth/render.h"
#include "flexvi/testing/target_poses.h"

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
  EXPECT_DOUBLE_EQ(Pattern::Parse("circles:4x11:.5").spacing, 0.5);
  for (const char* bad : {"chessboard:9x7", "chess:9x7:20", "chessboard:1x7:20", "chessboard:9x7:-2",
                          "chessboard:2147483648x2:20", "chessboard:9x7:20.", "chessboard:9x7:1.2.3",
                          "chessboard:9x7:nan", "chessboard:9x7:inf", "chessboard:9x7:1e5", "chessboard:1001x2:20",
                          "chessboard:9x7:20m m", "chessboard:+9x7:20", "chessboard:9x7:0"})
    EXPECT_THROW(Pattern::Parse(bad), Error) << bad;
  EXPECT_THROW(Pattern::Parse("chessboard:9x7:" + std::string(400, '9')), Error);
  // Long input: no regex recursion (27,000 characters overflowed the stack).
  for (const std::string& big : std::vector<std::string>{std::string(27000, '9'), "chessboard:9x7:" + std::string(27000, '1'),
                                 "chessboard:" + std::string(27000, 'x')}) {
    try {
      Pattern::Parse(big);
      ADD_FAILURE() << "accepted " << big.size() << " characters";
    } catch (const Error& e) {
      EXPECT_LT(std::string(e.what()).size(), 300u);  // The input is not echoed whole.
    }
  }
}

TEST(DetectTest, CacheEntriesAreValidated) {
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  std::string points;
  for (int i = 0; i < 63; ++i) points += std::string(i ? "," : "") + "[" + std::to_string(10 + i) + ",20.5]";
  Detection d;
  EXPECT_TRUE(ParseCacheEntry(R"({"width":1360,"height":1024,"found":true,"points":[)" + points + "]}", pattern, &d));
  EXPECT_EQ(d.points.size(), 63u);
  EXPECT_DOUBLE_EQ(d.points[62].x(), 72);
  EXPECT_TRUE(ParseCacheEntry(R"({"width":1360,"height":1024,"found":false,"reason":"x","points":[]})", pattern, &d));
  for (const std::string& bad : std::vector<std::string>{
           R"({"width":1360,"height":1024,"found":true,"points":[]})",  // found, no points: --draw crashed
        R"({"width":1360,"height":1024,"found":true,"points":[[1,2]]})",
        R"({"width":1360,"height":1024,"found":false,"points":[)" + points + "]}",
        R"({"width":0,"height":1024,"found":false,"points":[]})",
        R"({"width":"1360","height":1024,"found":false,"points":[]})",
        R"({"width":1360,"height":1024,"found":1,"points":[]})",
        R"({"width":10,"height":10,"found":true,"points":[)" + points + "]}",  // outside the image
        R"([1,2])", "", "{", R"({"width":1e300,"height":1024,"found":false,"points":[]})"})
    EXPECT_FALSE(ParseCacheEntry(bad, pattern, &d)) << bad;
}

TEST(DetectTest, TruncatedImagesAreRefused) {
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  const Camera camera = ExampleCamera();
  const cv::Mat image =
      TargetRenderer(camera, pattern).Render(RandomTargetPoses(camera, pattern, 1, 1)[0], 0.7, 2.0, 1);
  for (const char* ext : {".jpg", ".png"}) {
    std::vector<uchar> buf;
    ASSERT_TRUE(cv::imencode(ext, image, buf));
    const std::string bytes(buf.begin(), buf.end());
    EXPECT_NO_THROW(CheckImageComplete(bytes, std::string("a") + ext));
    EXPECT_NO_THROW(CheckImageComplete(bytes + "trailing", std::string("a") + ext));
    EXPECT_THROW(CheckImageComplete(bytes.substr(0, bytes.size() * 2 / 3), std::string("a") + ext), Error) << ext;
  }
}

// Detected corners sit on the rendered truth, in canonical order, also when the board
// is turned by 180 degrees (the detector may number it from the other end).
TEST(DetectTest, ChessboardCornersMatchTruthInCanonicalOrder) {
  const Camera camera = ExampleCamera();
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  const TargetRenderer renderer(camera, pattern);
  const Rigid3 upright = RandomTargetPoses(camera, pattern, 1, 5)[0];
  // The same board turned by 180 degrees about its centre (in its own plane).
  const Rigid3 turn = testing::TargetTurnedHalfwayRound(pattern);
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
