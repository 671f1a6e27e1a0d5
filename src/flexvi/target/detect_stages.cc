#include "flexvi/target/detect_stages.h"

#include <algorithm>
#include <utility>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "flexvi/target/symmetric_corner.h"

namespace flexvi::detect_stages {

namespace {

constexpr int kSearchFlags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE;

}  // namespace

void ToFullImagePixels(double scale, std::vector<cv::Point2f>* corners) {
  for (auto& p : *corners)
    p = (p + cv::Point2f(0.5f, 0.5f)) * static_cast<float>(scale) - cv::Point2f(0.5f, 0.5f);
}

int ReductionFactor(int side_px, int max_side_px) { return (side_px + max_side_px - 1) / max_side_px; }

bool SearchReducedScale(const cv::Mat& grey, const cv::Size& size, int max_side_px,
                        std::vector<cv::Point2f>* corners) {
  // An integer reduction (pixel blocks averaged: cv::resize's fast path, 0.3 ms) to at
  // most max_side_px; cornerSubPix then starts from these corners.
  const int factor = ReductionFactor(std::max(grey.cols, grey.rows), max_side_px);
  if (std::min(grey.cols, grey.rows) < factor)
    return false;  // nothing would be left of the short side
  cv::Mat small;
  cv::resize(grey, small, cv::Size(), 1.0 / factor, 1.0 / factor, cv::INTER_AREA);
  if (!cv::findChessboardCorners(small, size, *corners, kSearchFlags)) return false;
  ToFullImagePixels(factor, corners);
  return true;
}

bool SearchGatedFullSize(const cv::Mat& grey, const cv::Size& size, int max_side_px,
                         std::vector<cv::Point2f>* corners) {
  const double scale = static_cast<double>(max_side_px) / std::max(grey.cols, grey.rows);
  cv::Mat small;
  cv::resize(grey, small, cv::Size(), scale, scale, cv::INTER_AREA);
  std::vector<cv::Point2f> coarse;
  if (!cv::findChessboardCorners(small, size, coarse, kSearchFlags)) return false;
  ToFullImagePixels(1.0 / scale, &coarse);
  if (!cv::findChessboardCorners(grey, size, *corners, kSearchFlags)) *corners = coarse;
  return true;
}

bool FindChessboard(const cv::Mat& grey, const cv::Size& size, const DetectorOptions& options,
                    std::vector<cv::Point2f>* corners) {
  const int side = std::max(grey.cols, grey.rows);
  if (options.max_search_side_px == 0 || side <= options.max_search_side_px)
    return cv::findChessboardCorners(grey, size, *corners, kSearchFlags);
  if (!options.search_full_resolution && SearchReducedScale(grey, size, options.max_search_side_px, corners))
    return true;
  return SearchGatedFullSize(grey, size, options.max_search_side_px, corners);
}

cv::Rect CornersBox(const std::vector<cv::Point2f>& corners, int margin_px, const cv::Size& image) {
  float x0 = corners[0].x, y0 = corners[0].y, x1 = x0, y1 = y0;
  for (const auto& c : corners) {
    x0 = std::min(x0, c.x); x1 = std::max(x1, c.x);
    y0 = std::min(y0, c.y); y1 = std::max(y1, c.y);
  }
  return cv::Rect(cv::Point(static_cast<int>(x0) - margin_px, static_cast<int>(y0) - margin_px),
                  cv::Point(static_cast<int>(x1) + margin_px + 1, static_cast<int>(y1) + margin_px + 1)) &
         cv::Rect(0, 0, image.width, image.height);
}

cv::Mat SmoothAroundCorners(const cv::Mat& grey, const std::vector<cv::Point2f>& corners,
                            const DetectorOptions& options) {
  if (options.subpix_blur_sigma_px <= 0) return grey;
  // Smoothed only where the refinements read. Isolated, for OpenCV's bit-exact 8-bit
  // smoothing (a submatrix gets another implementation, whose rounding differs by a grey
  // level in places).
  const int margin = std::max(options.subpix_half_window, options.symmetric_max_half_window) + 16;
  const cv::Rect box = CornersBox(corners, margin, grey.size());
  cv::Mat refine_on = grey.clone();
  cv::Mat out = refine_on(box);
  cv::GaussianBlur(grey(box), out, cv::Size(), options.subpix_blur_sigma_px, 0,
                   cv::BORDER_REFLECT_101 | cv::BORDER_ISOLATED);
  return refine_on;
}

void SubPixRefine(const cv::Mat& refine_on, const DetectorOptions& options, std::vector<cv::Point2f>* corners) {
  const int w = options.subpix_half_window;
  const cv::TermCriteria stop(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, options.subpix_max_iterations,
                              options.subpix_epsilon_px);
  cv::cornerSubPix(refine_on, *corners, cv::Size(w, w), cv::Size(-1, -1), stop);
}

std::vector<int> SymmetricHalfWindows(const std::vector<cv::Point2f>& corners, const cv::Size& size,
                                      const DetectorOptions& options) {
  // Each corner's window from its nearest grid neighbour, so that it stays near the four
  // squares around the corner on small, far or slanted boards.
  std::vector<int> half(corners.size());
  for (int r = 0; r < size.height; ++r)
    for (int c = 0; c < size.width; ++c) {
      const int i = r * size.width + c;
      double nearest = 1e9;
      for (const auto& [dc, dr] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
        const int cc = c + dc, rr = r + dr;
        if (cc < 0 || rr < 0 || cc >= size.width || rr >= size.height) continue;
        nearest = std::min(nearest, cv::norm(corners[i] - corners[rr * size.width + cc]));
      }
      half[i] = std::min(options.symmetric_max_half_window,
                         static_cast<int>(options.symmetric_window_fraction * nearest));
    }
  return half;
}

void SymmetricRefine(const cv::Mat& refine_on, const std::vector<int>& half_windows,
                     std::vector<cv::Point2f>* corners) {
  const SymmetricCornerRefiner refiner(refine_on, {});
  for (size_t i = 0; i < corners->size(); ++i) refiner.Refine(&(*corners)[i], half_windows[i]);
}

void RefineChessboardCorners(const cv::Mat& grey, const cv::Size& size, const DetectorOptions& options,
                             std::vector<cv::Point2f>* corners) {
  const cv::Mat refine_on = SmoothAroundCorners(grey, *corners, options);
  SubPixRefine(refine_on, options, corners);
  if (!options.symmetric_refinement) return;
  SymmetricRefine(refine_on, SymmetricHalfWindows(*corners, size, options), corners);
}

Detection FinishDetection(const Pattern& pattern, const cv::Size& image, bool found,
                          const std::vector<cv::Point2f>& corners) {
  Detection d;
  d.width = image.width;
  d.height = image.height;
  if (!found || static_cast<int>(corners.size()) != pattern.NumPoints()) {
    d.reason = "target " + pattern.KindName() + " " + std::to_string(pattern.columns) + "x" +
               std::to_string(pattern.rows) + " not found";
    return d;
  }
  d.found = true;
  for (const auto& c : corners) d.points.emplace_back(c.x, c.y);
  CanonicaliseOrder(pattern, &d.points);
  return d;
}

}  // namespace flexvi::detect_stages
