#include "flexvi/target/charuco.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/imgproc.hpp>

#include "flexvi/core/error.h"
#include "flexvi/target/symmetric_corner.h"

namespace flexvi {

namespace {

struct DictionaryName {
  const char* name;
  int id;    // cv::aruco::PREDEFINED_DICTIONARY_NAME
  int size;  // markers
};

constexpr DictionaryName kDictionaries[] = {
    {"DICT_4X4_50", cv::aruco::DICT_4X4_50, 50},         {"DICT_4X4_100", cv::aruco::DICT_4X4_100, 100},
    {"DICT_4X4_250", cv::aruco::DICT_4X4_250, 250},      {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000, 1000},
    {"DICT_5X5_50", cv::aruco::DICT_5X5_50, 50},         {"DICT_5X5_100", cv::aruco::DICT_5X5_100, 100},
    {"DICT_5X5_250", cv::aruco::DICT_5X5_250, 250},      {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000, 1000},
    {"DICT_6X6_50", cv::aruco::DICT_6X6_50, 50},         {"DICT_6X6_100", cv::aruco::DICT_6X6_100, 100},
    {"DICT_6X6_250", cv::aruco::DICT_6X6_250, 250},      {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000, 1000},
    {"DICT_7X7_50", cv::aruco::DICT_7X7_50, 50},         {"DICT_7X7_100", cv::aruco::DICT_7X7_100, 100},
    {"DICT_7X7_250", cv::aruco::DICT_7X7_250, 250},      {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000, 1000},
    {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL, 1024},
    {"DICT_APRILTAG_16h5", cv::aruco::DICT_APRILTAG_16h5, 30},
    {"DICT_APRILTAG_25h9", cv::aruco::DICT_APRILTAG_25h9, 35},
    {"DICT_APRILTAG_36h10", cv::aruco::DICT_APRILTAG_36h10, 2320},
    {"DICT_APRILTAG_36h11", cv::aruco::DICT_APRILTAG_36h11, 587},
};

const DictionaryName* FindDictionary(const std::string& name) {
  for (const auto& d : kDictionaries)
    if (name == d.name) return &d;
  return nullptr;
}

cv::Ptr<cv::aruco::CharucoBoard> MakeBoard(const Pattern& pattern) {
  const DictionaryName* d = FindDictionary(pattern.dictionary);
  Require(pattern.kind == PatternKind::kCharuco && d != nullptr, "not a ChArUco pattern: " + pattern.ToString());
  return cv::aruco::CharucoBoard::create(pattern.columns + 1, pattern.rows + 1, static_cast<float>(pattern.spacing),
                                         static_cast<float>(pattern.marker), cv::aruco::getPredefinedDictionary(d->id));
}

}  // namespace

int ArucoDictionarySize(const std::string& name) {
  const DictionaryName* d = FindDictionary(name);
  return d ? d->size : 0;
}

Detection DetectCharuco(const cv::Mat& grey, const Pattern& pattern, const DetectorOptions& options) {
  Detection d;
  d.width = grey.cols;
  d.height = grey.rows;
  const auto board = MakeBoard(pattern);
  std::vector<std::vector<cv::Point2f>> marker_corners, rejected;
  std::vector<int> marker_ids;
  const auto params = cv::aruco::DetectorParameters::create();
  cv::aruco::detectMarkers(grey, board->dictionary, marker_corners, marker_ids, params, rejected);
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  if (!marker_ids.empty()) {
    cv::aruco::refineDetectedMarkers(grey, board, marker_corners, marker_ids, rejected);
    cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, grey, board, corners, ids);
    // OpenCV 4.6 returns these corners half a pixel off its own convention (it adds
    // (0.5, 0.5) after its cornerSubPix): back to the centre of the top-left pixel at (0, 0).
    for (auto& c : corners) c -= cv::Point2f(0.5f, 0.5f);
  }
  const std::string not_found = "target " + pattern.ToString() + " not found: ";
  if (static_cast<int>(ids.size()) < options.min_corners) {
    d.reason = not_found + std::to_string(ids.size()) + " corners from " + std::to_string(marker_ids.size()) +
               " markers, at least " + std::to_string(options.min_corners) + " needed";
    return d;
  }
  if (cv::aruco::testCharucoCornersCollinear(board, ids)) {
    d.reason = not_found + "its " + std::to_string(ids.size()) + " corners are on one line";
    return d;
  }
  if (options.symmetric_refinement) {
    // The window must stay where the board is a plain chessboard: within the white margin
    // g = (square - marker) / 2 around each corner, on both axes of the board, whatever its
    // turn in the image (a 1 / sqrt(2) shorter half side).
    const double fraction = std::min(options.symmetric_window_fraction,
                                     (pattern.spacing - pattern.marker) / (2 * pattern.spacing) / std::sqrt(2.0));
    cv::Mat refine_on = grey;
    if (options.subpix_blur_sigma_px > 0) cv::GaussianBlur(grey, refine_on, cv::Size(), options.subpix_blur_sigma_px);
    const SymmetricCornerRefiner refiner(refine_on, {});
    std::vector<int> index_of(pattern.NumPoints(), -1);
    for (size_t k = 0; k < ids.size(); ++k) index_of[ids[k]] = static_cast<int>(k);
    const std::vector<cv::Point2f> start = corners;
    for (size_t k = 0; k < ids.size(); ++k) {
      const int c = ids[k] % pattern.columns, r = ids[k] / pattern.columns;
      double nearest = 1e9;
      for (const auto& [dc, dr] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
        const int cc = c + dc, rr = r + dr;
        if (cc < 0 || rr < 0 || cc >= pattern.columns || rr >= pattern.rows) continue;
        const int j = index_of[rr * pattern.columns + cc];
        if (j >= 0) nearest = std::min(nearest, cv::norm(start[k] - start[j]));
      }
      if (nearest > 1e8) continue;  // no neighbour seen: OpenCV's corner stays
      refiner.Refine(&corners[k], std::min(options.symmetric_max_half_window, static_cast<int>(fraction * nearest)));
    }
  }
  std::vector<size_t> order(ids.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return ids[a] < ids[b]; });
  d.found = true;
  for (const size_t k : order) {
    d.ids.push_back(ids[k]);
    d.points.emplace_back(corners[k].x, corners[k].y);
  }
  return d;
}

cv::Mat DrawCharucoBoard(const Pattern& pattern, int pixels_per_square, int margin_px) {
  Require(pixels_per_square >= 8 && margin_px >= 0, "a board image needs at least 8 pixels a square");
  const auto board = MakeBoard(pattern);
  const int w = (pattern.columns + 1) * pixels_per_square, h = (pattern.rows + 1) * pixels_per_square;
  Require(static_cast<double>(w + 2 * margin_px) * (h + 2 * margin_px) <= 4e8, "the board image would be too large");
  cv::Mat image;
  board->draw(cv::Size(w + 2 * margin_px, h + 2 * margin_px), image, margin_px, 1);
  return image;
}

std::string CharucoBoardSvg(const Pattern& pattern) {
  const auto board = MakeBoard(pattern);
  const std::string unit = pattern.unit == "cm" || pattern.unit == "in" || pattern.unit == "mm" ? pattern.unit : "mm";
  const double s = pattern.spacing, margin = s;
  const double width = (pattern.columns + 1) * s + 2 * margin, height = (pattern.rows + 1) * s + 2 * margin;
  std::string svg;
  char buf[256];
  std::snprintf(buf, sizeof(buf),
                "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" "
                "width=\"%.6g%s\" height=\"%.6g%s\" viewBox=\"0 0 %.6g %.6g\" shape-rendering=\"crispEdges\">\n",
                width, unit.c_str(), height, unit.c_str(), width, height);
  svg += buf;
  svg += "<!-- " + pattern.ToString() + ": board frame origin at the board's top-left corner (" +
         std::to_string(margin) + " " + pattern.unit + " inside the page), x right, y down -->\n";
  std::snprintf(buf, sizeof(buf), "<rect x=\"0\" y=\"0\" width=\"%.6g\" height=\"%.6g\" fill=\"white\"/>\n<g fill=\"black\">\n",
                width, height);
  svg += buf;
  const auto rect = [&](double x, double y, double w, double h) {
    std::snprintf(buf, sizeof(buf), "<rect x=\"%.6g\" y=\"%.6g\" width=\"%.6g\" height=\"%.6g\"/>\n", x + margin,
                  y + margin, w, h);
    svg += buf;
  };
  for (int y = 0; y <= pattern.rows; ++y)
    for (int x = 0; x <= pattern.columns; ++x)
      if ((x + y) % 2 == 0) rect(x * s, y * s, s, s);
  const int bits = board->dictionary->markerSize;
  const double module = pattern.marker / (bits + 2);  // one black border module a side
  for (size_t i = 0; i < board->ids.size(); ++i) {
    const cv::Point3f& tl = board->objPoints[i][0];
    const cv::Mat code = cv::aruco::Dictionary::getBitsFromByteList(
        board->dictionary->bytesList.rowRange(board->ids[i], board->ids[i] + 1), bits);
    for (int r = 0; r < bits + 2; ++r)
      for (int c = 0; c < bits + 2; ++c) {
        const bool border = r == 0 || c == 0 || r == bits + 1 || c == bits + 1;
        if (border || code.at<uint8_t>(r - 1, c - 1) == 0) rect(tl.x + c * module, tl.y + r * module, module, module);
      }
  }
  svg += "</g>\n</svg>\n";
  return svg;
}

}  // namespace flexvi
