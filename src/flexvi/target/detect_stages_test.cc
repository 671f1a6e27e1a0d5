// The stages of DetectInImage's chessboard path one by one, on rendered boards whose
// corners are known (synth/render.h), against OpenCV on the same input, or against
// numbers worked out by hand.
#include "flexvi/target/detect_stages.h"

#include <gtest/gtest.h>

#include <algorithm>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "flexvi/synth/render.h"
#include "flexvi/testing/target_poses.h"

namespace flexvi {
namespace {

using detect_stages::CornersBox;
using detect_stages::FindChessboard;
using detect_stages::FinishDetection;
using detect_stages::ReductionFactor;
using detect_stages::RefineChessboardCorners;
using detect_stages::SearchGatedFullSize;
using detect_stages::SearchReducedScale;
using detect_stages::SmoothAroundCorners;
using detect_stages::SubPixRefine;
using detect_stages::SymmetricHalfWindows;
using detect_stages::SymmetricRefine;
using detect_stages::ToFullImagePixels;

const Pattern kBoard = Pattern::Parse("chessboard:9x7:20");
const cv::Size kSize(9, 7);

std::vector<Eigen::Vector2d> ToEigen(const std::vector<cv::Point2f>& c) {
  std::vector<Eigen::Vector2d> out;
  for (const auto& p : c) out.emplace_back(p.x, p.y);
  return out;
}

// Mean and largest distance of corners to the truth, taking the truth in either order
// (OpenCV's search numbers a symmetric board from either end).
struct Errors {
  double mean = 0, median = 0, max = 0;
  int within_1px = 0;
};
Errors ErrorsToTruth(const std::vector<cv::Point2f>& corners, std::vector<Eigen::Vector2d> truth) {
  const std::vector<Eigen::Vector2d> c = ToEigen(corners);
  if (c.size() != truth.size()) return {1e9, 1e9};
  if ((c.front() - truth.front()).norm() > (c.front() - truth.back()).norm()) std::reverse(truth.begin(), truth.end());
  Errors e;
  std::vector<double> d;
  for (size_t i = 0; i < c.size(); ++i) d.push_back((c[i] - truth[i]).norm());
  for (double x : d) {
    e.mean += x / d.size();
    e.within_1px += x <= 1.0;
  }
  std::sort(d.begin(), d.end());
  e.median = d[d.size() / 2];
  e.max = d.back();
  return e;
}

// Rendered 1360 x 1024 views (ExampleCamera) of the 9 x 7 board, tilted up to 50 degrees,
// blurred (sigma 1 px) and with noise of 2 grey levels, as detect_test.cc renders them.
struct RenderedViews {
  Camera camera = ExampleCamera();
  TargetRenderer renderer{camera, kBoard};
  std::vector<Rigid3> poses;
  std::vector<cv::Mat> images;
  explicit RenderedViews(int count) {
    PoseSamplingOptions po;
    po.max_tilt_deg = 50;
    poses = RandomTargetPoses(camera, kBoard, count, 17, po);
    for (size_t k = 0; k < poses.size(); ++k) images.push_back(renderer.Render(poses[k], 1.0, 2.0, 100 + k));
  }
  std::vector<Eigen::Vector2d> Truth(size_t k) const { return renderer.TruePoints(poses[k]); }
};

TEST(DetectStagesTest, ReductionFactorAndPixelCentres) {
  EXPECT_EQ(ReductionFactor(1360, 820), 2);
  EXPECT_EQ(ReductionFactor(1640, 820), 2);
  EXPECT_EQ(ReductionFactor(1641, 820), 3);
  EXPECT_EQ(ReductionFactor(820, 820), 1);
  // Pixel 0 of a 2x reduction averages full pixels 0 and 1: its centre is at 0.5.
  std::vector<cv::Point2f> c = {{0, 0}, {10, 3.25f}};
  ToFullImagePixels(2.0, &c);
  EXPECT_FLOAT_EQ(c[0].x, 0.5f);
  EXPECT_FLOAT_EQ(c[0].y, 0.5f);
  EXPECT_FLOAT_EQ(c[1].x, 20.5f);
  EXPECT_FLOAT_EQ(c[1].y, 7.0f);
  c = {{1, 1}};
  ToFullImagePixels(3.0, &c);
  EXPECT_FLOAT_EQ(c[0].x, 4.0f);  // full pixels 3, 4, 5
}

// The search at half size (1360 -> 680 px) finds the board's corners within a pixel of the
// truth but for a few on steeply tilted boards: a start for cornerSubPix, not a result.
TEST(DetectStagesTest, ReducedScaleSearchIsWithinAPixelOfTheTruth) {
  const RenderedViews views(6);
  int within_1px = 0;
  for (size_t k = 0; k < views.images.size(); ++k) {
    std::vector<cv::Point2f> corners;
    ASSERT_TRUE(SearchReducedScale(views.images[k], kSize, 820, &corners)) << k;
    const Errors e = ErrorsToTruth(corners, views.Truth(k));
    // Measured: means 0.07 to 0.15 px, maxima 0.18 to 0.44 px, but on the most tilted view
    // (5) a median of 0.69 px with one corner 3.3 px off (cornerSubPix brings them to
    // within 0.07 px: RefinementsComeToTheTruth).
    EXPECT_LT(e.median, 1.0) << k;
    EXPECT_LT(e.max, 4.0) << k;
    within_1px += e.within_1px;
  }
  EXPECT_GE(within_1px, 0.9 * 6 * 63);  // measured 361 of 378
  // A grey image holds no board.
  std::vector<cv::Point2f> corners;
  EXPECT_FALSE(SearchReducedScale(cv::Mat(1024, 1360, CV_8U, cv::Scalar(128)), kSize, 820, &corners));
}

// The gate at 820 px, then OpenCV's own search at full size: the corners are OpenCV's on
// the same image; nothing where the gate finds no board.
TEST(DetectStagesTest, GatedSearchGivesOpenCVsFullSizeCorners) {
  const RenderedViews views(2);
  const int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE;
  for (size_t k = 0; k < views.images.size(); ++k) {
    std::vector<cv::Point2f> gated, opencv;
    ASSERT_TRUE(SearchGatedFullSize(views.images[k], kSize, 820, &gated)) << k;
    ASSERT_TRUE(cv::findChessboardCorners(views.images[k], kSize, opencv, flags));
    ASSERT_EQ(gated.size(), opencv.size());
    for (size_t i = 0; i < gated.size(); ++i) EXPECT_EQ(gated[i], opencv[i]) << k << " " << i;
    // FindChessboard takes this path with search_full_resolution, and the reduced-scale
    // one by default.
    DetectorOptions full;
    full.search_full_resolution = true;
    std::vector<cv::Point2f> found, reduced;
    ASSERT_TRUE(FindChessboard(views.images[k], kSize, full, &found));
    EXPECT_EQ(found, gated);
    ASSERT_TRUE(FindChessboard(views.images[k], kSize, DetectorOptions(), &found));
    ASSERT_TRUE(SearchReducedScale(views.images[k], kSize, 820, &reduced));
    EXPECT_EQ(found, reduced);
  }
  std::vector<cv::Point2f> corners;
  EXPECT_FALSE(SearchGatedFullSize(cv::Mat(1024, 1360, CV_8U, cv::Scalar(128)), kSize, 820, &corners));
}

TEST(DetectStagesTest, CornersBoxByHand) {
  const std::vector<cv::Point2f> c = {{10.7f, 20.2f}, {100.9f, 50.5f}, {50, 30}};
  EXPECT_EQ(CornersBox(c, 5, cv::Size(1000, 1000)), cv::Rect(5, 15, 101, 41));  // x 5..105, y 15..55
  EXPECT_EQ(CornersBox(c, 30, cv::Size(120, 70)), cv::Rect(0, 0, 120, 70));     // cut by the image
}

// The smoothed box: deeper than the kernel's radius inside it, the whole image's
// smoothing, bit for bit; outside it the image itself.
TEST(DetectStagesTest, SmoothingInsideTheBoxEqualsTheWholeImagesSmoothing) {
  const RenderedViews views(1);
  const cv::Mat& grey = views.images[0];
  std::vector<cv::Point2f> corners;
  ASSERT_TRUE(SearchReducedScale(grey, kSize, 820, &corners));
  const DetectorOptions o;
  const cv::Mat smoothed = SmoothAroundCorners(grey, corners, o);
  cv::Mat whole;
  cv::GaussianBlur(grey, whole, cv::Size(), o.subpix_blur_sigma_px, 0, cv::BORDER_REFLECT_101);
  const cv::Rect box = CornersBox(corners, std::max(o.subpix_half_window, o.symmetric_max_half_window) + 16, grey.size());
  ASSERT_GT(box.area(), 10000);
  ASSERT_LT(box.area(), grey.rows * grey.cols);
  const int radius = 4;  // sigma 1 px: OpenCV's 8-bit kernel is 7 taps
  const cv::Rect inner(box.x + radius, box.y + radius, box.width - 2 * radius, box.height - 2 * radius);
  int inside_differ = 0, outside_differ = 0, inside_changed = 0;
  for (int y = 0; y < grey.rows; ++y)
    for (int x = 0; x < grey.cols; ++x) {
      const uchar s = smoothed.at<uchar>(y, x);
      if (inner.contains({x, y})) {
        inside_differ += s != whole.at<uchar>(y, x);
        inside_changed += s != grey.at<uchar>(y, x);
      } else if (!box.contains({x, y})) {
        outside_differ += s != grey.at<uchar>(y, x);
      }
    }
  EXPECT_EQ(inside_differ, 0);
  EXPECT_EQ(outside_differ, 0);
  EXPECT_GT(inside_changed, inner.area() / 10);  // the noise is smoothed away
  // Without smoothing the refinements read the image itself.
  DetectorOptions raw;
  raw.subpix_blur_sigma_px = 0;
  EXPECT_EQ(SmoothAroundCorners(grey, corners, raw).data, grey.data);
}

// From the reduced-scale search's corners (0.07 to 0.9 px off on average), cornerSubPix on the smoothed
// image comes within 0.05 px of the truth, and the point-symmetry refinement closer still.
TEST(DetectStagesTest, RefinementsComeToTheTruth) {
  const RenderedViews views(6);
  const DetectorOptions o;
  double search = 0, subpix = 0, symmetric = 0;
  for (size_t k = 0; k < views.images.size(); ++k) {
    std::vector<cv::Point2f> corners;
    ASSERT_TRUE(SearchReducedScale(views.images[k], kSize, 820, &corners)) << k;
    search += ErrorsToTruth(corners, views.Truth(k)).mean / views.images.size();
    const cv::Mat refine_on = SmoothAroundCorners(views.images[k], corners, o);
    SubPixRefine(refine_on, o, &corners);
    const Errors after_subpix = ErrorsToTruth(corners, views.Truth(k));
    subpix += after_subpix.mean / views.images.size();
    EXPECT_LT(after_subpix.max, 0.25) << k;  // measured 0.06 to 0.20 px
    SymmetricRefine(refine_on, SymmetricHalfWindows(corners, kSize, o), &corners);
    symmetric += ErrorsToTruth(corners, views.Truth(k)).mean / views.images.size();
  }
  RecordProperty("search_px", std::to_string(search));
  RecordProperty("subpix_px", std::to_string(subpix));
  RecordProperty("symmetric_px", std::to_string(symmetric));
  EXPECT_GT(search, 0.2);
  EXPECT_LT(subpix, 0.05);
  EXPECT_LT(symmetric, 0.6 * subpix) << "symmetric " << symmetric << " px, cornerSubPix " << subpix << " px";
  EXPECT_LT(symmetric, 0.03);
}

// Windows by hand on a 3 x 3 grid, columns 40 px apart and rows 25 px, with the last
// corner moved up by 10 px: int(0.5 x nearest distance), at most the maximum.
TEST(DetectStagesTest, SymmetricWindowsFollowTheNearestNeighbour) {
  std::vector<cv::Point2f> grid;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) grid.emplace_back(40.f * c, 25.f * r);
  grid[8].y = 40;  // (80, 50) -> (80, 40): 15 px below corner 5, 40.8 px beside corner 7
  DetectorOptions o;
  // nearest: 25 (int(12.5) = 12) but corners 5 and 8, 15 px apart (int(7.5) = 7).
  EXPECT_EQ(SymmetricHalfWindows(grid, cv::Size(3, 3), o), (std::vector<int>{12, 12, 12, 12, 12, 7, 12, 12, 7}));
  o.symmetric_max_half_window = 10;
  EXPECT_EQ(SymmetricHalfWindows(grid, cv::Size(3, 3), o), (std::vector<int>{10, 10, 10, 10, 10, 7, 10, 10, 7}));
  o.symmetric_window_fraction = 0.3;  // int(7.5) and int(4.5)
  EXPECT_EQ(SymmetricHalfWindows(grid, cv::Size(3, 3), o), (std::vector<int>{7, 7, 7, 7, 7, 4, 7, 7, 4}));
  // A 2 x 1 grid: each corner's only neighbour.
  EXPECT_EQ(SymmetricHalfWindows({{0, 0}, {100, 0}}, cv::Size(2, 1), DetectorOptions()), (std::vector<int>{30, 30}));
}

// A corner whose window is too small (below 2 px) or leaves the image keeps its place.
TEST(DetectStagesTest, SymmetricRefinementKeepsCornersItCannotRefine) {
  const RenderedViews views(1);
  std::vector<cv::Point2f> corners;
  ASSERT_TRUE(SearchReducedScale(views.images[0], kSize, 820, &corners));
  const std::vector<cv::Point2f> start = corners;
  std::vector<int> half(corners.size(), 1);
  half[0] = 10;
  SymmetricRefine(views.images[0], half, &corners);
  EXPECT_NE(corners[0], start[0]);
  for (size_t i = 1; i < corners.size(); ++i) EXPECT_EQ(corners[i], start[i]) << i;
  std::vector<cv::Point2f> edge = {{3.f, 3.f}};
  SymmetricRefine(views.images[0], {10}, &edge);
  EXPECT_EQ(edge[0], cv::Point2f(3.f, 3.f));
}

// The final checks: every corner or no detection (with its reason), and the canonical
// numbering of a board turned by 180 degrees: its point 0 is the truth's last.
TEST(DetectStagesTest, FinishingNumbersATurnedBoardCanonically) {
  const Camera camera = ExampleCamera();
  const TargetRenderer renderer(camera, kBoard);
  const Rigid3 upright = RandomTargetPoses(camera, kBoard, 1, 5)[0];
  const Rigid3 turn = testing::TargetTurnedHalfwayRound(kBoard);
  for (bool turned : {false, true}) {
    const Rigid3 pose = turned ? upright * turn : upright;
    const cv::Mat image = renderer.Render(pose, 0.7, 2.0, 11);
    std::vector<Eigen::Vector2d> truth = renderer.TruePoints(pose);
    if (turned) std::reverse(truth.begin(), truth.end());
    std::vector<cv::Point2f> corners;
    ASSERT_TRUE(FindChessboard(image, kSize, DetectorOptions(), &corners));
    RefineChessboardCorners(image, kSize, DetectorOptions(), &corners);
    // Either numbering the search gave, reversed or not, finishes as the same canonical one.
    for (bool reverse : {false, true}) {
      std::vector<cv::Point2f> c = corners;
      if (reverse) std::reverse(c.begin(), c.end());
      const Detection d = FinishDetection(kBoard, image.size(), true, c);
      ASSERT_TRUE(d.found);
      EXPECT_EQ(d.width, 1360);
      EXPECT_EQ(d.height, 1024);
      ASSERT_EQ(d.points.size(), truth.size());
      double mean = 0;
      for (size_t i = 0; i < truth.size(); ++i) mean += (d.points[i] - truth[i]).norm() / truth.size();
      EXPECT_LT(mean, 0.03) << "turned=" << turned << " reverse=" << reverse;
      EXPECT_LT(d.points.front().x(), d.points.back().x());
    }
    // The stages in order are DetectInImage's chessboard path.
    const Detection whole = DetectInImage(image, kBoard, DetectorOptions());
    const Detection staged = FinishDetection(kBoard, image.size(), true, corners);
    EXPECT_EQ(whole.points, staged.points);
  }
  const std::vector<cv::Point2f> some(62, cv::Point2f(10, 10));
  for (const Detection& d : {FinishDetection(kBoard, cv::Size(1360, 1024), false, {}),
                             FinishDetection(kBoard, cv::Size(1360, 1024), true, some)}) {
    EXPECT_FALSE(d.found);
    EXPECT_EQ(d.reason, "target chessboard 9x7 not found");
    EXPECT_TRUE(d.points.empty());
    EXPECT_EQ(d.width, 1360);
  }
}

}  // namespace
}  // namespace flexvi
