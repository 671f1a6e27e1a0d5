// AprilGrid boards against rendered truth (corners and their ids, views cut by the image
// border), and mono calibration from them against the true camera.
#include "flexvi/target/aprilgrid.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <map>

#include <opencv2/aruco.hpp>

#include "flexvi/calib/mono_calibration.h"
#include "flexvi/calib/stereo_geometry.h"
#include "flexvi/core/error.h"
#include "flexvi/synth/render.h"

namespace flexvi {
namespace {

constexpr const char* kGrid = "aprilgrid:6x6:25mm:0.3";

TEST(AprilGridTest, PatternParsesAndRejects) {
  const Pattern p = Pattern::Parse(kGrid);
  EXPECT_EQ(p.kind, PatternKind::kAprilGrid);
  EXPECT_TRUE(p.HasIds());
  EXPECT_EQ(p.columns, 12);  // 2 corners a tag
  EXPECT_EQ(p.rows, 12);
  EXPECT_EQ(p.NumPoints(), 144);
  EXPECT_DOUBLE_EQ(p.spacing, 25);
  EXPECT_DOUBLE_EQ(p.tag_spacing, 0.3);
  EXPECT_EQ(p.ToString(), "aprilgrid:6x6:25mm:0.3");
  EXPECT_EQ(Pattern::Parse(p.ToString()).ToString(), p.ToString());
  EXPECT_EQ(Pattern::Parse("aprilgrid:6x7:0.088m:0.3").unit, "m");
  for (const char* bad : {"aprilgrid:6x6:25", "aprilgrid:6x6:25:0", "aprilgrid:6x6:25:1.5", "aprilgrid:1x1:25:0.3",
                          "aprilgrid:30x30:25:0.3", "aprilgrid:6x6:25:0.3mm", "aprilgrid:6x6:-1:0.3",
                          "aprilgrid:6x6:25:0.3:x"})
    EXPECT_THROW(Pattern::Parse(bad), Error) << bad;
}

// Kalibr's corner ids and positions (GridCalibrationTargetAprilgrid): point r * 12 + c at
// ((c / 2) (1 + s) T + (c % 2) T, (r / 2) (1 + s) T + (r % 2) T), tag k's corners base,
// base + 1, base + 13, base + 12 with base = (k / 6) 24 + (k % 6) 2.
TEST(AprilGridTest, PointsAreKalibrs) {
  const Pattern p = Pattern::Parse(kGrid);
  const double t = 25, g = 1.3 * 25;
  EXPECT_TRUE(p.Point(0).isApprox(Eigen::Vector3d(0, 0, 0)));
  EXPECT_TRUE(p.Point(1).isApprox(Eigen::Vector3d(t, 0, 0)));
  EXPECT_TRUE(p.Point(2).isApprox(Eigen::Vector3d(g, 0, 0)));
  EXPECT_TRUE(p.Point(12).isApprox(Eigen::Vector3d(0, t, 0)));
  EXPECT_TRUE(p.Point(13).isApprox(Eigen::Vector3d(t, t, 0)));
  EXPECT_TRUE(p.Point(24).isApprox(Eigen::Vector3d(0, g, 0)));
  EXPECT_TRUE(p.Point(143).isApprox(Eigen::Vector3d(5 * g + t, 5 * g + t, 0)));
  // At the tag size, the neighbours are the tags' sides: 36 tags x 4 (the smallest
  // distance is the gap between tags, 0.3 x 25 mm).
  const auto sides = TargetNeighbourPairs(p.Points(), t);
  EXPECT_EQ(sides.size(), 144u);
  for (const auto& [a, b] : sides) EXPECT_NEAR((p.Point(a) - p.Point(b)).norm(), t, 1e-9);
  EXPECT_NEAR(SmallestPointDistance(p.Points()), g - t, 1e-9);
}

struct RenderedSet {
  Camera camera = ExampleCamera();
  Pattern pattern = Pattern::Parse(kGrid);
  std::vector<Rigid3> poses;
  std::vector<cv::Mat> images;
  std::vector<std::vector<Eigen::Vector2d>> truth;
};

RenderedSet Render(int views, uint64_t seed, double min_visible) {
  RenderedSet set;
  PoseSamplingOptions po;
  po.min_visible_fraction = min_visible;  // below 1: views cut by the image border
  po.max_tilt_deg = 45;
  set.poses = RandomTargetPoses(set.camera, set.pattern, views, seed, po);
  const TargetRenderer renderer(set.camera, set.pattern);
  for (size_t k = 0; k < set.poses.size(); ++k) {
    set.images.push_back(renderer.Render(set.poses[k], 0.8, 2.0, seed * 100 + k));
    set.truth.push_back(renderer.TruePoints(set.poses[k]));
  }
  return set;
}

// Every corner found, with its id, against the rendered truth: with and without the
// point-symmetry refinement; the largest error bounds a wrong id too.
TEST(AprilGridTest, CornersMatchRenderedTruthOnPartialViews) {
  const RenderedSet set = Render(16, 5, 0.3);
  DetectorOptions with, without;
  without.symmetric_refinement = false;
  double sum_with = 0, sum_without = 0, worst = 0;
  int n = 0, found = 0, partial = 0;
  for (size_t k = 0; k < set.images.size(); ++k) {
    const Detection a = DetectInImage(set.images[k], set.pattern, with);
    const Detection b = DetectInImage(set.images[k], set.pattern, without);
    if (!a.found) continue;
    ++found;
    partial += static_cast<int>(a.points.size()) < set.pattern.NumPoints();
    // The same tags; a corner whose window ends near the image border may be kept by one
    // and dropped by the other: compared on the corners both kept.
    for (size_t i = 1; i < a.ids.size(); ++i) ASSERT_LT(a.ids[i - 1], a.ids[i]);
    for (size_t i = 0; i < a.points.size(); ++i) {
      const double e = (a.points[i] - set.truth[k][a.ids[i]]).norm();
      worst = std::max(worst, e);
      const auto j = std::find(b.ids.begin(), b.ids.end(), a.ids[i]);
      if (j == b.ids.end()) continue;
      sum_with += e;
      sum_without += (b.points[j - b.ids.begin()] - set.truth[k][a.ids[i]]).norm();
      ++n;
    }
  }
  const double mean_with = sum_with / n, mean_without = sum_without / n;
  std::printf("AprilGrid corners: %d of %zu views found, %d partial, %d corners; mean error against truth %.4f px "
              "(symmetric refinement; worst %.4f px) and %.4f px (cornerSubPix)\n",
              found, set.images.size(), partial, n, mean_with, worst, mean_without);
  RecordProperty("symmetric_px", std::to_string(mean_with));
  RecordProperty("subpix_px", std::to_string(mean_without));
  EXPECT_GE(found, 14);
  EXPECT_GE(partial, 6);
  EXPECT_LT(mean_with, 0.05);
  EXPECT_LT(worst, 0.5);
  EXPECT_LT(mean_with, mean_without);
}

// The same tags by OpenCV's aruco module (DICT_APRILTAG_36h11, markerBorderBits 2, its
// cornerSubPix refinement), on the corners both kept, against the rendered truth.
TEST(AprilGridTest, CornersAgainstOpenCVsArucoOnTheSameImages) {
  const RenderedSet set = Render(16, 5, 0.3);
  const auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_APRILTAG_36h11);
  const auto params = cv::aruco::DetectorParameters::create();
  params->markerBorderBits = 2;
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  std::vector<double> ours, theirs;
  int tags_cv = 0, tags_ours = 0;
  for (size_t v = 0; v < set.images.size(); ++v) {
    std::vector<std::vector<cv::Point2f>> corners;
    std::vector<int> ids;
    cv::aruco::detectMarkers(set.images[v], dict, corners, ids, params);
    const Detection d = DetectInImage(set.images[v], set.pattern, {});
    std::map<int, Eigen::Vector2d> by_id;
    for (size_t k = 0; k < d.ids.size(); ++k) by_id[d.ids[k]] = d.points[k];
    tags_ours += static_cast<int>(d.ids.size()) / 4;
    for (size_t i = 0; i < ids.size(); ++i) {
      if (ids[i] >= 36) continue;
      ++tags_cv;
      // OpenCV's corner 0 is, on these tags, the bottom-right one of the upright tag
      // (AprilTag's drawing), then clockwise: Kalibr's b + 1, b, b + 12, b + 13.
      const int b = (ids[i] / 6) * 24 + (ids[i] % 6) * 2;
      const int id[4] = {b + 1, b, b + 12, b + 13};
      for (int k = 0; k < 4; ++k) {
        if (!by_id.count(id[k])) continue;
        const Eigen::Vector2d& t = set.truth[v][id[k]];
        theirs.push_back((Eigen::Vector2d(corners[i][k].x, corners[i][k].y) - t).norm());
        ours.push_back((by_id[id[k]] - t).norm());
      }
    }
  }
  ASSERT_GT(ours.size(), 1000u);
  const auto mean = [](const std::vector<double>& e) { double s = 0; for (double x : e) s += x; return s / e.size(); };
  const auto median = [](std::vector<double> e) { std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end()); return e[e.size() / 2]; };
  std::printf("AprilGrid tags: OpenCV's aruco found %d, ours %d; on %zu corners both kept, error against truth: "
              "OpenCV mean %.4f px (median %.4f), ours mean %.4f px (median %.4f)\n",
              tags_cv, tags_ours, ours.size(), mean(theirs), median(theirs), mean(ours), median(ours));
  RecordProperty("opencv_px", std::to_string(mean(theirs)));
  EXPECT_LT(mean(ours), mean(theirs));
  EXPECT_LT(median(ours), median(theirs));
}

// A whole board in view: every one of its 144 corners.
TEST(AprilGridTest, WholeBoardGivesEveryCorner) {
  const RenderedSet set = Render(4, 3, 1.0);
  for (size_t k = 0; k < set.images.size(); ++k) {
    const Detection d = DetectInImage(set.images[k], set.pattern, {});
    ASSERT_TRUE(d.found) << d.reason;
    EXPECT_EQ(static_cast<int>(d.points.size()), set.pattern.NumPoints()) << "view " << k;
  }
}

// Mono calibration from partial views recovers the synthetic camera.
TEST(AprilGridTest, CalibrationFromPartialViewsRecoversTheCamera) {
  const RenderedSet set = Render(20, 11, 0.3);
  std::vector<Detection> detections;
  int partial = 0;
  for (const auto& image : set.images) {
    detections.push_back(DetectInImage(image, set.pattern, {}));
    if (detections.back().found)
      partial += static_cast<int>(detections.back().points.size()) < set.pattern.NumPoints();
  }
  const auto views = ViewsFromDetections(set.pattern, detections);
  ASSERT_GE(views.size(), 16u);
  EXPECT_GE(partial, 8);
  MonoCalibrationOptions o;
  o.compute_std_dev = false;
  const MonoCalibrationResult r = CalibrateCamera(views, set.camera.width(), set.camera.height(), o);
  const auto& t = set.camera.params();
  const auto& p = r.camera.params();
  double worst_px = 0;
  for (int y = 0; y < 1024; y += 64)
    for (int x = 0; x < 1360; x += 64) {
      const Eigen::Vector2d px(x, y), xy = set.camera.Unproject(px);
      worst_px = std::max(worst_px, (r.camera.Project(Eigen::Vector3d(xy.x(), xy.y(), 1)) - px).norm());
    }
  std::printf("AprilGrid calibration, %zu views (%d partial): rms %.4f px, fx %+.3f fy %+.3f cx %+.3f cy %+.3f px "
              "from the truth, worst pixel over the image %.3f px\n",
              views.size(), partial, r.rms_px, p[0] - t[0], p[1] - t[1], p[2] - t[2], p[3] - t[3], worst_px);
  RecordProperty("worst_px", std::to_string(worst_px));
  EXPECT_LT(r.rms_px, 0.1);
  EXPECT_LT(std::abs(p[0] - t[0]), 2.0);
  EXPECT_LT(std::abs(p[1] - t[1]), 2.0);
  EXPECT_LT(std::abs(p[2] - t[2]), 2.0);
  EXPECT_LT(std::abs(p[3] - t[3]), 2.0);
  EXPECT_LT(worst_px, 0.3);
}

TEST(AprilGridTest, BoardImageAndSvg) {
  const Pattern p = Pattern::Parse(kGrid);
  const int ppm = 6, margin = 60;  // 60 pixels a tag, gaps of 18
  const double ppu = ppm * 10 / 25.0, gap = 0.3 * 25;
  const cv::Mat image = DrawAprilGrid(p, ppu, margin);
  const int w = static_cast<int>(std::lround((6 * 25 + 7 * gap) * ppu)) + 2 * margin;
  ASSERT_EQ(image.cols, w);
  ASSERT_EQ(image.rows, w);
  // Tag 0 bottom left: the corner square below-left of it black, its border black.
  const auto pixel = [&](double x, double y) {  // board point -> pixel (as printed, y up)
    return Eigen::Vector2d(margin + (x + gap) * ppu - 0.5, image.rows - margin - (y + gap) * ppu - 0.5);
  };
  const Eigen::Vector2d square = pixel(-gap / 2, -gap / 2), border = pixel(1, 1), gap_px = pixel(12.5, -gap / 2);
  EXPECT_EQ(image.at<uint8_t>(static_cast<int>(square.y()), static_cast<int>(square.x())), 0);
  EXPECT_EQ(image.at<uint8_t>(static_cast<int>(border.y()), static_cast<int>(border.x())), 0);
  EXPECT_EQ(image.at<uint8_t>(static_cast<int>(gap_px.y()), static_cast<int>(gap_px.x())), 255);
  // The drawn board is found, every corner with its id where Kalibr's frame puts it.
  const Detection d = DetectInImage(image, p, {});
  ASSERT_TRUE(d.found) << d.reason;
  EXPECT_EQ(static_cast<int>(d.points.size()), p.NumPoints());
  for (size_t k = 0; k < d.points.size(); ++k)
    EXPECT_LT((d.points[k] - pixel(p.Point(d.Id(k)).x(), p.Point(d.Id(k)).y())).norm(), 0.3) << "id " << d.Id(k);
  const std::string svg = AprilGridSvg(p);
  EXPECT_NE(svg.find("width=\"252.5mm\""), std::string::npos) << svg.substr(0, 300);  // 6 tags, 7 gaps, a tag of margin a side
  EXPECT_NE(svg.find("<svg"), std::string::npos);
}

}  // namespace
}  // namespace flexvi
