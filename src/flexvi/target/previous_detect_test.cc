// The faster chessboard pipeline (issue 13) against the previous implementation, kept here
// verbatim as the reference: the gate at 820 px then OpenCV's search at full size, the
// whole image smoothed, cornerSubPix, and the point-symmetry refinement as it was (a float
// patch with Sobel gradients, bilinear samples of each, one 4 x 4 rank update an offset).
// The corners must agree to 1e-3 px.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "flexvi/core/files.h"
#include "flexvi/synth/render.h"
#include "flexvi/target/detect.h"
#include "flexvi/target/symmetric_corner.h"

namespace flexvi {
namespace {

bool Sample(const cv::Mat& img, const cv::Mat& gx, const cv::Mat& gy, double x, double y, double* v, double* dx,
            double* dy) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= img.cols || y0 + 1 >= img.rows) return false;
  const double ax = x - x0, ay = y - y0;
  auto bil = [&](const cv::Mat& m) {
    const float* r0 = m.ptr<float>(y0);
    const float* r1 = m.ptr<float>(y0 + 1);
    return (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x0 + 1]) + ay * ((1 - ax) * r1[x0] + ax * r1[x0 + 1]);
  };
  *v = bil(img);
  *dx = bil(gx);
  *dy = bil(gy);
  return true;
}

// SymmetricCornerRefiner::Refine before issue 13.
bool PreviousRefine(const cv::Mat& image, cv::Point2f* corner, int h) {
  const SymmetricCornerOptions options;
  if (h < 2) return false;
  const int margin = h + static_cast<int>(std::ceil(options.max_shift_px)) + 2;
  const int x0 = static_cast<int>(std::floor(corner->x)) - margin, y0 = static_cast<int>(std::floor(corner->y)) - margin;
  const cv::Rect box(x0, y0, 2 * margin + 2, 2 * margin + 2);
  if (box.x < 0 || box.y < 0 || box.br().x > image.cols || box.br().y > image.rows) return false;
  cv::Mat patch, gx, gy;
  image(box).convertTo(patch, CV_32F);
  cv::Sobel(patch, gx, CV_32F, 1, 0, 1, 0.5);
  cv::Sobel(patch, gy, CV_32F, 0, 1, 1, 0.5);
  std::vector<Eigen::Vector3d> offsets;
  const double sigma = 0.5 * h;
  for (int dyi = -h; dyi <= h; ++dyi)
    for (int dxi = 0; dxi <= h; ++dxi)
      if (dxi > 0 || dyi > 0) offsets.emplace_back(dxi, dyi, std::exp(-(dxi * dxi + dyi * dyi) / (2 * sigma * sigma)));
  const Eigen::Vector2d origin(x0, y0);
  Eigen::Vector2d q = Eigen::Vector2d(corner->x, corner->y) - origin;
  const Eigen::Vector2d start = q;
  for (int it = 0; it < options.max_iterations; ++it) {
    Eigen::Matrix4d jtj = Eigen::Matrix4d::Zero();
    Eigen::Vector4d jtr = Eigen::Vector4d::Zero();
    for (const auto& o : offsets) {
      double a, ax, ay, b, bx, by;
      if (!Sample(patch, gx, gy, q.x() + o.x(), q.y() + o.y(), &a, &ax, &ay) ||
          !Sample(patch, gx, gy, q.x() - o.x(), q.y() - o.y(), &b, &bx, &by))
        return false;
      const Eigen::Vector4d j(ax - bx, ay - by, -2.0 * o.x(), -2.0 * o.y());
      jtj.selfadjointView<Eigen::Lower>().rankUpdate(j, o.z());
      jtr += o.z() * (a - b) * j;
    }
    jtj = jtj.selfadjointView<Eigen::Lower>();
    const Eigen::Vector4d delta = jtj.ldlt().solve(-jtr);
    if (!delta.allFinite()) return false;
    q += delta.head<2>();
    if ((q - start).norm() > options.max_shift_px) return false;
    if (delta.head<2>().norm() < options.stop_step_px) break;
  }
  const Eigen::Vector2d refined = q + origin;
  *corner = cv::Point2f(static_cast<float>(refined.x()), static_cast<float>(refined.y()));
  return true;
}

// DetectInImage for a chessboard with the default options, before issue 13.
Detection PreviousDetect(const cv::Mat& grey, const Pattern& pattern) {
  const DetectorOptions options;
  Detection d;
  const cv::Size size(pattern.columns, pattern.rows);
  const int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE;
  const int side = std::max(grey.cols, grey.rows);
  bool gate = true, found = false;
  std::vector<cv::Point2f> coarse, corners;
  if (side > 820) {
    const double scale = 820.0 / side;
    cv::Mat small;
    cv::resize(grey, small, cv::Size(), scale, scale, cv::INTER_AREA);
    gate = cv::findChessboardCorners(small, size, coarse, flags);
    for (auto& c : coarse)
      c = (c + cv::Point2f(0.5f, 0.5f)) * static_cast<float>(1.0 / scale) - cv::Point2f(0.5f, 0.5f);
  }
  if (gate) {
    found = cv::findChessboardCorners(grey, size, corners, flags);
    if (!found && !coarse.empty()) {
      corners = coarse;
      found = true;
    }
  }
  if (!found) return d;
  cv::Mat refine_on;
  cv::GaussianBlur(grey, refine_on, cv::Size(), 1.0);
  cv::cornerSubPix(refine_on, corners, cv::Size(11, 11), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01));
  const std::vector<cv::Point2f> start = corners;
  for (int r = 0; r < size.height; ++r)
    for (int c = 0; c < size.width; ++c) {
      const int i = r * size.width + c;
      double nearest = 1e9;
      for (const auto& [dc, dr] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
        const int cc = c + dc, rr = r + dr;
        if (cc < 0 || rr < 0 || cc >= size.width || rr >= size.height) continue;
        nearest = std::min(nearest, cv::norm(start[i] - start[rr * size.width + cc]));
      }
      PreviousRefine(refine_on, &corners[i], std::min(30, static_cast<int>(0.5 * nearest)));
    }
  d.found = true;
  for (const auto& c : corners) d.points.emplace_back(c.x, c.y);
  CanonicaliseOrder(pattern, &d.points);
  return d;
}

// The refinement alone, from the same starts, on rendered boards: the same corners.
TEST(PreviousDetectTest, SymmetricRefinementMatchesPreviousImplementation) {
  const Camera camera = ExampleCamera();
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  const TargetRenderer renderer(camera, pattern);
  double worst = 0;
  int refined = 0;
  for (const auto& pose : RandomTargetPoses(camera, pattern, 4, 23)) {
    cv::Mat image = renderer.Render(pose, 1.0, 2.0, 5);
    cv::GaussianBlur(image, image, cv::Size(), 1.0);
    const SymmetricCornerRefiner refiner(image, {});
    for (const auto& p : renderer.TruePoints(pose))
      for (const int h : {4, 11, 30}) {
        // Start 0.4 px off the truth, where cornerSubPix leaves a corner at worst.
        const cv::Point2f start(static_cast<float>(p.x() + 0.3), static_cast<float>(p.y() - 0.25));
        cv::Point2f a = start, b = start;
        const bool ok_a = refiner.Refine(&a, h), ok_b = PreviousRefine(image, &b, h);
        ASSERT_EQ(ok_a, ok_b);
        if (!ok_a) continue;
        ++refined;
        worst = std::max(worst, static_cast<double>(cv::norm(a - b)));
      }
  }
  EXPECT_GT(refined, 700);
  // Measured: 2e-5 px (float sums instead of double).
  EXPECT_LT(worst, 1e-4);
}

// Every image of the real captures: the same images found, the same corners to 1e-3 px.
TEST(PreviousDetectRealTest, CornersMatchPreviousImplementationOnRealImages) {
  const std::string dir = std::string(FLEXVI_SHARED_DATA) + "/stereo-chessboard-9x7";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "no real data at " << dir;
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  const auto files = ExpandImageSet(dir + "/*.jpg");
  ASSERT_EQ(files.size(), 240u);
  double worst = 0;
  int found = 0, corners = 0, over = 0;
  for (const auto& f : files) {
    const cv::Mat grey = ReadImage(f, cv::IMREAD_GRAYSCALE);
    const Detection now = DetectInImage(grey, pattern, {});
    const Detection before = PreviousDetect(grey, pattern);
    ASSERT_EQ(now.found, before.found) << f;
    if (!now.found) continue;
    ++found;
    for (size_t i = 0; i < now.points.size(); ++i) {
      const double d = (now.points[i] - before.points[i]).norm();
      over += d > 1e-3;
      ++corners;
      worst = std::max(worst, d);
    }
  }
  RecordProperty("max_difference_px", std::to_string(worst));
  RecordProperty("corners_over_1e-3_px", std::to_string(over));
  EXPECT_EQ(found, 239);
  EXPECT_EQ(corners, 239 * 63);
  // Measured: 2 of 15057 corners differ by more than 1e-3 px (0.0037 and 0.0028 px, both
  // in cam2_137.jpg): their window's half size, int(0.5 x the nearest neighbour's
  // distance), is 19 before and 20 now, that neighbour being 39.9994 px away after
  // cornerSubPix from the previous start and 40.0011 px from the new one. The previous
  // implementation moves those corners as much for a 0.002 px change of its own start.
  EXPECT_LE(over, 3);
  EXPECT_LT(worst, 5e-3);
}

}  // namespace
}  // namespace flexvi

namespace flexvi {
namespace {

// The refinement smooths only the board's bounding box, isolated (OpenCV's bit-exact 8-bit
// smoothing runs only on a whole image or an isolated box; a submatrix gets another
// implementation that rounds differently): inside the box, 3 pixels (the kernel's radius)
// from its edges, the pixels must be those of the whole image smoothed.
TEST(PreviousDetectTest, SmoothingABoxEqualsSmoothingTheImage) {
  const Camera camera = ExampleCamera();
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  const cv::Mat image = TargetRenderer(camera, pattern).Render(RandomTargetPoses(camera, pattern, 1, 3)[0], 1.0, 2.0, 5);
  cv::Mat whole;
  cv::GaussianBlur(image, whole, cv::Size(), 1.0);
  for (const cv::Rect box : {cv::Rect(0, 0, 300, 200), cv::Rect(401, 233, 517, 391), cv::Rect(1000, 800, 360, 224),
                             cv::Rect(0, 233, 1360, 391), cv::Rect(0, 0, 1360, 1024), cv::Rect(400, 0, 520, 1024)}) {
    cv::Mat part = image.clone();
    cv::Mat out = part(box);
    cv::GaussianBlur(image(box), out, cv::Size(), 1.0, 0, cv::BORDER_REFLECT_101 | cv::BORDER_ISOLATED);
    const cv::Rect inner = cv::Rect(box.x + 3, box.y + 3, box.width - 6, box.height - 6);
    cv::Mat diff = part(inner) != whole(inner);
    std::vector<cv::Point> where;
    cv::findNonZero(diff, where);
    EXPECT_EQ(where.size(), 0u) << box << " first " << (where.empty() ? cv::Point() : where[0]) << " last " << (where.empty() ? cv::Point() : where.back());
  }
}

}  // namespace
}  // namespace flexvi
