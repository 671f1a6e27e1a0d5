#include "flexvi/target/aprilgrid.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include <opencv2/imgproc.hpp>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/common/zarray.h>
#include <apriltag/tag36h11.h>
}

#include "flexvi/core/error.h"
#include "flexvi/target/symmetric_corner.h"

namespace flexvi {

namespace {

constexpr int kModules = 10;      // a tag's side in modules: 2 black, 6 data, 2 black
constexpr int kBorderModules = 2;  // Kalibr's blackTagBorder

// The family 36h11 with Kalibr's border of two modules: the same codes and bit order, the
// bits one module further in (AprilTag 3 reads a family's layout from these fields).
struct Family36h11Border2 {
  apriltag_family_t* standard = nullptr;
  apriltag_family_t family{};
  std::vector<uint32_t> bit_x, bit_y;
  Family36h11Border2() {
    standard = tag36h11_create();
    family = *standard;
    family.width_at_border = standard->width_at_border + 2;  // 10
    family.total_width = standard->total_width + 2;          // 12
    bit_x.assign(standard->bit_x, standard->bit_x + standard->nbits);
    bit_y.assign(standard->bit_y, standard->bit_y + standard->nbits);
    for (auto& b : bit_x) ++b;
    for (auto& b : bit_y) ++b;
    family.bit_x = bit_x.data();
    family.bit_y = bit_y.data();
    family.impl = nullptr;
    family.name = const_cast<char*>("tag36h11 (black border 2)");
  }
  ~Family36h11Border2() { tag36h11_destroy(standard); }
  Family36h11Border2(const Family36h11Border2&) = delete;
  Family36h11Border2& operator=(const Family36h11Border2&) = delete;
};

// One detector per thread (AprilTag 3: a family belongs to one detector; adding it builds
// a decoding table, so it is done once).
struct ThreadDetector {
  Family36h11Border2 tags;
  apriltag_detector_t* detector = nullptr;
  ThreadDetector() {
    detector = apriltag_detector_create();
    apriltag_detector_add_family_bits(detector, &tags.family, 1);
    detector->nthreads = 1;
    detector->quad_decimate = 1.0f;
    detector->quad_sigma = 0.0f;
    detector->refine_edges = true;
  }
  ~ThreadDetector() {
    apriltag_detector_remove_family(detector, &tags.family);  // frees its decoding table
    apriltag_detector_destroy(detector);
  }
  ThreadDetector(const ThreadDetector&) = delete;
  ThreadDetector& operator=(const ThreadDetector&) = delete;
};

// The tag's modules (row from the top of the upright tag, column), true for black: the
// border, and the data bits where the code's bit is 0 (bit i, from the most significant,
// at the family's (bit_x[i], bit_y[i]) inside the border, as apriltag_to_image draws it).
std::vector<std::vector<bool>> TagModules(const apriltag_family_t* standard, int id) {
  std::vector<std::vector<bool>> black(kModules, std::vector<bool>(kModules, true));
  const uint64_t code = standard->codes[id];
  const int inside = kBorderModules - 1;  // the standard layout counts from a 1-module border
  for (uint32_t i = 0; i < standard->nbits; ++i)
    if (code & (uint64_t{1} << (standard->nbits - i - 1)))
      black[standard->bit_y[i] + inside][standard->bit_x[i] + inside] = false;
  return black;
}

}  // namespace

std::vector<BoardRect> AprilGridBlackRects(const Pattern& pattern) {
  Require(pattern.kind == PatternKind::kAprilGrid, "not an AprilGrid pattern: " + pattern.ToString());
  apriltag_family_t* standard = tag36h11_create();
  const double t = pattern.spacing, s = pattern.tag_spacing * t, m = t / kModules, pitch = t + s;
  std::vector<BoardRect> rects;
  for (int tr = 0; tr < pattern.TagRows(); ++tr)
    for (int tc = 0; tc < pattern.TagColumns(); ++tc) {
      const auto black = TagModules(standard, tr * pattern.TagColumns() + tc);
      const double x0 = tc * pitch, y0 = tr * pitch;
      for (int r = 0; r < kModules; ++r)
        for (int c = 0; c < kModules; ++c)
          if (black[r][c])  // row 0 at the top of the tag (largest y)
            rects.push_back({x0 + c * m, y0 + (kModules - 1 - r) * m, x0 + (c + 1) * m, y0 + (kModules - r) * m});
    }
  tag36h11_destroy(standard);
  for (int j = 0; j <= pattern.TagRows(); ++j)
    for (int i = 0; i <= pattern.TagColumns(); ++i)
      rects.push_back({i * pitch - s, j * pitch - s, i * pitch, j * pitch});
  return rects;
}

BoardRect AprilGridExtent(const Pattern& pattern) {
  const double t = pattern.spacing, s = pattern.tag_spacing * t;
  return {-s, -s, pattern.TagColumns() * (t + s), pattern.TagRows() * (t + s)};
}

void FillAprilGrid(const Pattern& pattern, double pixels_per_unit, double origin_u, double origin_v, int black,
                   cv::Mat* image) {
  Require(image->type() == CV_8U, "FillAprilGrid draws on an 8-bit image");
  cv::Mat cover(image->size(), CV_32F, cv::Scalar(0));
  for (const BoardRect& r : AprilGridBlackRects(pattern)) {
    const double u0 = origin_u + r.x0 * pixels_per_unit, u1 = origin_u + r.x1 * pixels_per_unit;
    const double v0 = origin_v + r.y0 * pixels_per_unit, v1 = origin_v + r.y1 * pixels_per_unit;
    const int ua = std::max(0, static_cast<int>(std::floor(u0))), ub = std::min(cover.cols - 1, static_cast<int>(std::ceil(u1)) - 1);
    const int va = std::max(0, static_cast<int>(std::floor(v0))), vb = std::min(cover.rows - 1, static_cast<int>(std::ceil(v1)) - 1);
    for (int v = va; v <= vb; ++v) {
      const double cy = std::min<double>(v + 1, v1) - std::max<double>(v, v0);
      float* row = cover.ptr<float>(v);
      for (int u = ua; u <= ub; ++u) row[u] += static_cast<float>(cy * (std::min<double>(u + 1, u1) - std::max<double>(u, u0)));
    }
  }
  for (int v = 0; v < image->rows; ++v) {
    uint8_t* out = image->ptr<uint8_t>(v);
    const float* c = cover.ptr<float>(v);
    for (int u = 0; u < image->cols; ++u) {
      const double k = std::min(1.0f, c[u]);
      out[u] = static_cast<uint8_t>(std::lround(out[u] + (black - out[u]) * k));
    }
  }
}

cv::Mat DrawAprilGrid(const Pattern& pattern, double pixels_per_unit, int margin_px) {
  const double ppu = pixels_per_unit;
  Require(ppu * pattern.spacing >= 2 * kModules && margin_px >= 0, "a board image needs at least 2 pixels a module");
  const BoardRect e = AprilGridExtent(pattern);
  const int w = static_cast<int>(std::ceil((e.x1 - e.x0) * ppu)) + 2 * margin_px;
  const int h = static_cast<int>(std::ceil((e.y1 - e.y0) * ppu)) + 2 * margin_px;
  Require(static_cast<double>(w) * h <= 4e8, "the board image would be too large");
  // Drawn in board coordinates (rows along +y), then flipped: the print has y up.
  cv::Mat image(h, w, CV_8U, cv::Scalar(255));
  FillAprilGrid(pattern, ppu, margin_px - e.x0 * ppu, margin_px - e.y0 * ppu, 0, &image);
  cv::flip(image, image, 0);
  return image;
}

std::string AprilGridSvg(const Pattern& pattern) {
  const std::string unit = pattern.unit == "cm" || pattern.unit == "in" || pattern.unit == "mm" ? pattern.unit : "mm";
  const BoardRect e = AprilGridExtent(pattern);
  const double margin = pattern.spacing;
  const double width = e.x1 - e.x0 + 2 * margin, height = e.y1 - e.y0 + 2 * margin;
  std::string svg;
  char buf[320];
  std::snprintf(buf, sizeof(buf),
                "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" "
                "width=\"%.6g%s\" height=\"%.6g%s\" viewBox=\"0 0 %.6g %.6g\" shape-rendering=\"crispEdges\">\n",
                width, unit.c_str(), height, unit.c_str(), width, height);
  svg += buf;
  svg += "<!-- " + pattern.ToString() +
         ": Kalibr's frame, origin at the bottom-left corner of tag 0 (bottom left), x right, y up -->\n";
  std::snprintf(buf, sizeof(buf),
                "<rect x=\"0\" y=\"0\" width=\"%.6g\" height=\"%.6g\" fill=\"white\"/>\n<g fill=\"black\">\n", width,
                height);
  svg += buf;
  for (const BoardRect& r : AprilGridBlackRects(pattern)) {
    // SVG's y runs down: the board's y = e.y1 is at the top margin.
    std::snprintf(buf, sizeof(buf), "<rect x=\"%.6g\" y=\"%.6g\" width=\"%.6g\" height=\"%.6g\"/>\n",
                  r.x0 - e.x0 + margin, e.y1 - r.y1 + margin, r.x1 - r.x0, r.y1 - r.y0);
    svg += buf;
  }
  svg += "</g>\n</svg>\n";
  return svg;
}

Detection DetectAprilGrid(const cv::Mat& grey, const Pattern& pattern, const DetectorOptions& options) {
  Require(pattern.kind == PatternKind::kAprilGrid && grey.type() == CV_8U, "DetectAprilGrid: an AprilGrid, 8-bit");
  Detection d;
  d.width = grey.cols;
  d.height = grey.rows;
  thread_local ThreadDetector td;
  // The corner squares touch the tags diagonally: shrink the black by a pixel (a 3 x 3
  // maximum) so that each tag has its white ring. On 16 rendered partial views: 377 tags
  // found this way, 51 on the image itself, 255 shrinking by 2 pixels (data modules of
  // 5 to 10 pixels wear away).
  cv::Mat opened;
  cv::dilate(grey, opened, cv::Mat());
  image_u8_t im{opened.cols, opened.rows, static_cast<int32_t>(opened.step), opened.data};
  zarray_t* found = apriltag_detector_detect(td.detector, &im);
  const int tags = pattern.TagColumns() * pattern.TagRows();
  std::map<int, std::array<cv::Point2f, 4>> by_id;
  std::map<int, int> count;
  for (int i = 0; i < zarray_size(found); ++i) {
    apriltag_detection_t* det = nullptr;
    zarray_get(found, i, &det);
    if (det->id < 0 || det->id >= tags || det->hamming > 1) continue;
    ++count[det->id];
    std::array<cv::Point2f, 4> p;
    for (int k = 0; k < 4; ++k) p[k] = cv::Point2f(static_cast<float>(det->p[k][0]), static_cast<float>(det->p[k][1]));
    by_id[det->id] = p;
  }
  apriltag_detections_destroy(found);
  const std::string not_found = "target " + pattern.ToString() + " not found: ";
  const int cols = pattern.columns;
  std::vector<std::pair<int, cv::Point2f>> corners;  // id, image point
  std::vector<int> half_windows;
  for (const auto& [id, p] : by_id) {
    if (count[id] != 1) continue;  // a tag seen twice: neither is trusted
    // AprilTag 3's corners wrap the tag counter-clockwise from (-1, 1) in its frame:
    // bottom left, bottom right, top right, top left of the upright tag, i.e. Kalibr's
    // corner ids base, base + 1, base + cols + 1, base + cols.
    const int base = (id / pattern.TagColumns()) * 2 * cols + (id % pattern.TagColumns()) * 2;
    const int ids[4] = {base, base + 1, base + cols + 1, base + cols};
    for (int k = 0; k < 4; ++k) {
      // The window stays inside the tag's black border (2 of its 10 modules) and the
      // corner square, on both axes whatever the tag's turn (1 / sqrt(2)).
      const double side = 0.5 * (cv::norm(p[k] - p[(k + 1) % 4]) + cv::norm(p[k] - p[(k + 3) % 4]));
      const double fraction = std::min(static_cast<double>(kBorderModules) / kModules, pattern.tag_spacing);
      half_windows.push_back(std::min(options.symmetric_max_half_window,
                                      static_cast<int>(0.9 * fraction * side / std::sqrt(2.0))));
      corners.emplace_back(ids[k], p[k]);
    }
  }
  if (static_cast<int>(corners.size()) < options.min_corners) {
    d.reason = not_found + std::to_string(corners.size()) + " corners from " + std::to_string(corners.size() / 4) +
               " tags, at least " + std::to_string(options.min_corners) + " needed";
    return d;
  }
  cv::Mat refine_on = grey;
  if (options.subpix_blur_sigma_px > 0) cv::GaussianBlur(grey, refine_on, cv::Size(), options.subpix_blur_sigma_px);
  const SymmetricCornerRefiner refiner(refine_on, {});
  const cv::TermCriteria criteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, options.subpix_max_iterations,
                                  options.subpix_epsilon_px);
  std::vector<std::pair<int, cv::Point2f>> kept;
  for (size_t k = 0; k < corners.size(); ++k) {
    const int h = half_windows[k];
    if (h < 2) continue;  // a tag too small to refine its corners
    std::vector<cv::Point2f> one{corners[k].second};
    cv::cornerSubPix(refine_on, one, cv::Size(h, h), cv::Size(-1, -1), criteria);
    if (options.symmetric_refinement) refiner.Refine(&one[0], h);
    // A corner whose window is cut by the image border is dropped: the tag is whole in
    // view but the corner's surroundings are not (such corners were off by 1 to 5 px).
    const auto window_inside = [&](const cv::Point2f& c) {
      return c.x - h - 1 >= 0 && c.y - h - 1 >= 0 && c.x + h + 1 <= grey.cols - 1 && c.y + h + 1 <= grey.rows - 1;
    };
    const cv::Point2f q = one[0];
    if (!window_inside(corners[k].second) || !window_inside(q)) continue;
    kept.emplace_back(corners[k].first, q);
  }
  if (static_cast<int>(kept.size()) < options.min_corners) {
    d.reason = not_found + std::to_string(kept.size()) + " corners refined, at least " +
               std::to_string(options.min_corners) + " needed";
    return d;
  }
  std::sort(kept.begin(), kept.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  d.found = true;
  for (const auto& [id, q] : kept) {
    d.ids.push_back(id);
    d.points.emplace_back(q.x, q.y);
  }
  return d;
}

}  // namespace flexvi
