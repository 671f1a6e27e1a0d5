// ChArUco boards against rendered truth and against OpenCV's own ChArUco pipeline
// (detectMarkers, interpolateCornersCharuco, calibrateCameraCharuco) on the same images,
// views cut by the image border included.
#include "flexvi/target/charuco.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

#include "flexvi/calib/mono_calibration.h"
#include "flexvi/core/error.h"
#include "flexvi/synth/render.h"

namespace flexvi {
namespace {

constexpr const char* kBoard = "charuco:11x8:20:15:DICT_5X5_100";

TEST(CharucoTest, PatternParsesAndRejects) {
  const Pattern p = Pattern::Parse(kBoard);
  EXPECT_EQ(p.kind, PatternKind::kCharuco);
  EXPECT_EQ(p.columns, 10);  // inner corners
  EXPECT_EQ(p.rows, 7);
  EXPECT_DOUBLE_EQ(p.spacing, 20);
  EXPECT_DOUBLE_EQ(p.marker, 15);
  EXPECT_EQ(p.unit, "mm");
  EXPECT_EQ(p.ToString(), "charuco:11x8:20mm:15:DICT_5X5_100");
  EXPECT_EQ(Pattern::Parse(p.ToString()).ToString(), p.ToString());
  EXPECT_EQ(Pattern::Parse("charuco:5x7:0.04m:0.03m:DICT_4X4_50").unit, "m");
  // OpenCV's frame: corner 0 one square in from the board's outer corner, rows along x.
  EXPECT_EQ(p.Point(0), Eigen::Vector3d(20, 20, 0));
  EXPECT_EQ(p.Point(11), Eigen::Vector3d(40, 40, 0));
  for (const char* bad : {"charuco:11x8:20:15", "charuco:11x8:20:25:DICT_5X5_100", "charuco:2x8:20:15:DICT_5X5_100",
                          "charuco:11x8:20:15:DICT_5X5_7", "charuco:30x30:20:15:DICT_4X4_50",
                          "charuco:11x8:20mm:15m:DICT_5X5_100", "charuco:11x8:20:0:DICT_5X5_100"})
    EXPECT_THROW(Pattern::Parse(bad), Error) << bad;
}

// Our corner ids and positions are OpenCV's: the board frame of CharucoBoard::create.
TEST(CharucoTest, PointsAreOpenCVsChessboardCorners) {
  const Pattern p = Pattern::Parse(kBoard);
  const auto board = cv::aruco::CharucoBoard::create(11, 8, 20.f, 15.f,
                                                     cv::aruco::getPredefinedDictionary(cv::aruco::DICT_5X5_100));
  ASSERT_EQ(board->chessboardCorners.size(), static_cast<size_t>(p.NumPoints()));
  for (int i = 0; i < p.NumPoints(); ++i) {
    EXPECT_FLOAT_EQ(board->chessboardCorners[i].x, static_cast<float>(p.Point(i).x()));
    EXPECT_FLOAT_EQ(board->chessboardCorners[i].y, static_cast<float>(p.Point(i).y()));
  }
}

struct RenderedSet {
  Camera camera = ExampleCamera();
  Pattern pattern = Pattern::Parse(kBoard);
  std::vector<Rigid3> poses;
  std::vector<cv::Mat> images;
  std::vector<std::vector<Eigen::Vector2d>> truth;
};

RenderedSet Render(int views, uint64_t seed) {
  RenderedSet set;
  PoseSamplingOptions po;
  po.min_visible_fraction = 0.3;  // views cut by the image border
  po.max_tilt_deg = 45;
  set.poses = RandomTargetPoses(set.camera, set.pattern, views, seed, po);
  const TargetRenderer renderer(set.camera, set.pattern);
  for (size_t k = 0; k < set.poses.size(); ++k) {
    set.images.push_back(renderer.Render(set.poses[k], 0.8, 2.0, seed * 100 + k));
    set.truth.push_back(renderer.TruePoints(set.poses[k]));
  }
  return set;
}

double CornerError(const Detection& d, const std::vector<Eigen::Vector2d>& truth, int* count) {
  double sum = 0;
  for (size_t k = 0; k < d.points.size(); ++k) sum += (d.points[k] - truth[d.Id(k)]).norm();
  *count += static_cast<int>(d.points.size());
  return sum;
}

// Corners against the rendered truth: OpenCV's (interpolateCornersCharuco, which ends with
// cornerSubPix) and ours (the same, then the point-symmetry refinement); partial views.
TEST(CharucoTest, CornersMatchRenderedTruthOnPartialViews) {
  const RenderedSet set = Render(16, 7);
  DetectorOptions with, without;
  without.symmetric_refinement = false;
  double sum_with = 0, sum_without = 0;
  int n_with = 0, n_without = 0, found = 0, partial = 0;
  for (size_t k = 0; k < set.images.size(); ++k) {
    const Detection a = DetectInImage(set.images[k], set.pattern, with);
    const Detection b = DetectInImage(set.images[k], set.pattern, without);
    ASSERT_EQ(a.found, b.found);
    if (!a.found) continue;
    ++found;
    partial += static_cast<int>(a.points.size()) < set.pattern.NumPoints();
    ASSERT_EQ(a.ids, b.ids);
    for (size_t i = 1; i < a.ids.size(); ++i) ASSERT_LT(a.ids[i - 1], a.ids[i]);
    sum_with += CornerError(a, set.truth[k], &n_with);
    sum_without += CornerError(b, set.truth[k], &n_without);
  }
  const double mean_with = sum_with / n_with, mean_without = sum_without / n_without;
  std::printf("ChArUco corners: %d views found, %d partial, %d corners; mean error against truth %.4f px "
              "(symmetric refinement) and %.4f px (OpenCV's)\n", found, partial, n_with, mean_with, mean_without);
  RecordProperty("symmetric_px", std::to_string(mean_with));
  RecordProperty("opencv_px", std::to_string(mean_without));
  EXPECT_GE(found, 14);
  EXPECT_GE(partial, 6);
  EXPECT_LT(mean_with, 0.05);
  EXPECT_LT(mean_with, mean_without);
}

// Calibration from the same partial views: ours (our corners, our solver) against
// cv::aruco::calibrateCameraCharuco (OpenCV's corners and solver), both against the true
// camera.
TEST(CharucoTest, CalibrationFromPartialViewsBeatsOpenCVsCharucoCalibration) {
  const RenderedSet set = Render(20, 11);
  std::vector<Detection> detections;
  std::vector<std::vector<cv::Point2f>> cv_corners, cv_corners_centred;
  std::vector<std::vector<int>> cv_ids;
  const auto board = cv::aruco::CharucoBoard::create(11, 8, 20.f, 15.f,
                                                     cv::aruco::getPredefinedDictionary(cv::aruco::DICT_5X5_100));
  int partial = 0;
  for (const auto& image : set.images) {
    Detection d = DetectInImage(image, set.pattern, {});
    if (d.found) partial += static_cast<int>(d.points.size()) < set.pattern.NumPoints();
    detections.push_back(d);
    // OpenCV's own pipeline, as its tutorial has it.
    std::vector<std::vector<cv::Point2f>> mc;
    std::vector<int> mid;
    cv::aruco::detectMarkers(image, board->dictionary, mc, mid);
    if (mid.empty()) continue;
    std::vector<cv::Point2f> cc;
    std::vector<int> cid;
    cv::aruco::interpolateCornersCharuco(mc, mid, image, board, cc, cid);
    if (cid.size() >= 8) {
      cv_corners.push_back(cc);
      cv_ids.push_back(cid);
      // OpenCV 4.6's corners are (0.5, 0.5) px off its convention (the pixel centre at
      // integers, that of calibrateCamera and of the truth): corrected, for a fair second row.
      for (auto& c : cc) c -= cv::Point2f(0.5f, 0.5f);
      cv_corners_centred.push_back(cc);
    }
  }
  const auto views = ViewsFromDetections(set.pattern, detections);
  ASSERT_GE(views.size(), 16u);
  EXPECT_GE(partial, 8);
  MonoCalibrationOptions o;
  o.compute_std_dev = false;
  const MonoCalibrationResult ours = CalibrateCamera(views, set.camera.width(), set.camera.height(), o);
  const auto& t = set.camera.params();
  // Focal and principal point errors, and the largest pixel difference from the true
  // camera over the image (a grid of pixels, each ray projected by both).
  struct Errors {
    double f = 0, c = 0, px = 0;
  };
  const auto errors = [&](const Camera& cam) {
    Errors e;
    const auto& p = cam.params();
    e.f = std::max(std::abs(p[0] - t[0]), std::abs(p[1] - t[1]));
    e.c = std::max(std::abs(p[2] - t[2]), std::abs(p[3] - t[3]));
    for (int y = 0; y < 1024; y += 64)
      for (int x = 0; x < 1360; x += 64) {
        const Eigen::Vector2d px(x, y), xy = set.camera.Unproject(px);
        e.px = std::max(e.px, (cam.Project(Eigen::Vector3d(xy.x(), xy.y(), 1)) - px).norm());
      }
    return e;
  };
  const auto opencv = [&](const std::vector<std::vector<cv::Point2f>>& corners, double* rms) {
    cv::Mat k, dist;
    *rms = cv::aruco::calibrateCameraCharuco(corners, cv_ids, board, cv::Size(1360, 1024), k, dist);
    std::array<double, kNumIntrinsics> p{};
    p[0] = k.at<double>(0, 0); p[1] = k.at<double>(1, 1); p[2] = k.at<double>(0, 2); p[3] = k.at<double>(1, 2);
    for (int i = 0; i < 5; ++i) p[4 + i] = dist.at<double>(i);
    return Camera(1360, 1024, DistortionModel::kOpenCV5, p);
  };
  // Our solver on OpenCV's (centred) corners: the corners' share apart from the solver's.
  std::vector<ViewObservations> cv_views;
  for (size_t v = 0; v < cv_corners_centred.size(); ++v) {
    ViewObservations view;
    for (size_t k = 0; k < cv_ids[v].size(); ++k) {
      view.object_points.push_back(set.pattern.Point(cv_ids[v][k]));
      view.image_points.emplace_back(cv_corners_centred[v][k].x, cv_corners_centred[v][k].y);
    }
    cv_views.push_back(view);
  }
  const Errors e_ours_on_cv = errors(CalibrateCamera(cv_views, 1360, 1024, o).camera);
  double rms_cv = 0, rms_cv_centred = 0;
  const Errors e_ours = errors(ours.camera), e_cv = errors(opencv(cv_corners, &rms_cv)),
               e_cv_centred = errors(opencv(cv_corners_centred, &rms_cv_centred));
  std::printf("ChArUco calibration, %zu views (%d partial), error against the true camera (focal, principal point, "
              "worst pixel over the image):\n  ours: rms %.4f px, %.3f, %.3f, %.3f px\n"
              "  OpenCV's pipeline (%zu views): rms %.4f px, %.3f, %.3f, %.3f px\n"
              "  the same, its corners' half-pixel shift undone: rms %.4f px, %.3f, %.3f, %.3f px\n"
              "  our solver on those corners: %.3f, %.3f, %.3f px\n",
              views.size(), partial, ours.rms_px, e_ours.f, e_ours.c, e_ours.px, cv_corners.size(), rms_cv, e_cv.f,
              e_cv.c, e_cv.px, rms_cv_centred, e_cv_centred.f, e_cv_centred.c, e_cv_centred.px, e_ours_on_cv.f,
              e_ours_on_cv.c, e_ours_on_cv.px);
  RecordProperty("ours_worst_px", std::to_string(e_ours.px));
  RecordProperty("opencv_worst_px", std::to_string(e_cv.px));
  RecordProperty("opencv_centred_worst_px", std::to_string(e_cv_centred.px));
  EXPECT_LT(e_ours.f, 2.0);
  EXPECT_LT(e_ours.c, 2.0);
  EXPECT_LT(e_ours.px, 0.3);
  EXPECT_LT(e_ours.px, e_cv_centred.px);
  EXPECT_LT(e_ours.px, e_cv.px);
  EXPECT_LT(e_ours.px, e_ours_on_cv.px);  // the symmetric refinement's gain
}

TEST(CharucoTest, BoardImageAndSvg) {
  const Pattern p = Pattern::Parse(kBoard);
  const cv::Mat image = DrawCharucoBoard(p, 40, 40);
  ASSERT_EQ(image.cols, 11 * 40 + 80);
  ASSERT_EQ(image.rows, 8 * 40 + 80);
  EXPECT_EQ(image.at<uint8_t>(40 + 20, 40 + 20), 0);     // square (0, 0) is black
  EXPECT_EQ(image.at<uint8_t>(40 + 2, 40 + 40 + 2), 255);  // square (1, 0) white, a marker inside
  EXPECT_EQ(image.at<uint8_t>(10, 10), 255);             // margin
  // The drawn board is found, every corner with its id.
  const Detection d = DetectInImage(image, p, {});
  ASSERT_TRUE(d.found) << d.reason;
  EXPECT_EQ(static_cast<int>(d.points.size()), p.NumPoints());
  for (size_t k = 0; k < d.points.size(); ++k)
    EXPECT_LT((d.points[k] - Eigen::Vector2d(40 + p.Point(d.Id(k)).x() * 2 - 0.5, 40 + p.Point(d.Id(k)).y() * 2 - 0.5)).norm(), 0.6);
  const std::string svg = CharucoBoardSvg(p);
  EXPECT_NE(svg.find("width=\"260mm\""), std::string::npos);  // 11 squares + 2 of margin
  EXPECT_NE(svg.find("<svg"), std::string::npos);
}

// A board given with the wrong size (exit 0 and an RMS near 200 px before): the markers
// found do not fit its layout, and the message says which size does. Views rendered of
// an 11x8 board, partial ones among them; the right size passes on every view.
TEST(CharucoTest, WrongBoardSizeIsRefusedAndTheFittingSizeNamed) {
  const RenderedSet set = Render(6, 3);
  const auto error_of = [&](const std::string& board) {
    std::string message;
    for (const cv::Mat& image : set.images) {
      try {
        DetectInImage(image, Pattern::Parse(board), DetectorOptions());
      } catch (const Error& e) {
        message += std::string(e.what()) + "\n";  // partial views may see only some of the markers
      }
    }
    return message;
  };
  EXPECT_EQ(error_of(kBoard), "");
  const std::string transposed = error_of("charuco:8x11:20:15:DICT_5X5_100");
  EXPECT_NE(transposed.find("are not where charuco:8x11 places them"), std::string::npos) << transposed;
  EXPECT_NE(transposed.find("the markers fit charuco:11x8, the size transposed"), std::string::npos) << transposed;
  const std::string wider = error_of("charuco:12x9:20:15:DICT_5X5_100");
  EXPECT_NE(wider.find("they fit a board 11 squares across"), std::string::npos) << wider;
  const std::string smaller = error_of("charuco:10x7:20:15:DICT_5X5_100");
  EXPECT_NE(smaller.find("ids up to 43, but charuco:10x7 has 35 markers (ids 0-34): they fit a board 11 squares across"),
            std::string::npos) << smaller;
  // One more row than the board: its ids and corners are the board's, so it calibrates.
  EXPECT_EQ(error_of("charuco:11x9:20:15:DICT_5X5_100"), "");
}

// The layout the check assumes is OpenCV's: each marker of boards of even and odd sizes
// is drawn where the layout puts it (the marker's pixels in the board image decode to
// its id only there).
TEST(CharucoTest, BoardsOfEverySmallSizeDetectWithTheirOwnSize) {
  for (const char* board : {"charuco:4x4:20:15:DICT_4X4_50", "charuco:5x4:20:15:DICT_4X4_50", "charuco:5x6:20:15:DICT_4X4_50",
                            "charuco:7x4:20:15:DICT_4X4_50", "charuco:6x9:20:15:DICT_4X4_50"}) {
    const Pattern p = Pattern::Parse(board);
    cv::Mat image = DrawCharucoBoard(p, 60, 60);
    const Detection d = DetectInImage(image, p, DetectorOptions());
    EXPECT_TRUE(d.found) << board << ": " << d.reason;
    EXPECT_EQ(static_cast<int>(d.points.size()), p.NumPoints()) << board;
  }
}

// --dpi 10 drew markers of fewer pixels than modules: OpenCV's assertion before.
TEST(CharucoTest, TooFewPixelsForTheMarkersIsRefused) {
  const Pattern p = Pattern::Parse(kBoard);
  const int least = MinCharucoPixelsPerSquare(p);
  EXPECT_EQ(least, static_cast<int>(std::ceil(8 * 20.0 / 15)));  // 5x5 bits, a border module a side, a pixel spare
  EXPECT_THROW(DrawCharucoBoard(p, least - 1, 0), Error);
  EXPECT_EQ(DrawCharucoBoard(p, least, 0).cols, 11 * least);
  EXPECT_THROW(DrawCharucoBoard(Pattern::Parse("charuco:11x8:20:0.001:DICT_5X5_100"), 48, 0), Error);
}

}  // namespace
}  // namespace flexvi
