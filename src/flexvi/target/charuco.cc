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

// OpenCV 4.6's layout of a board `squares_x` squares across (CharucoBoard::create): the
// markers in the white squares (column and row of unlike parity), row by row from the
// top of the print, left to right. Square of marker `id`:
void MarkerSquare(int squares_x, int id, int* x, int* y) {
  const int in_pair = id % squares_x, even_row = squares_x / 2;
  *y = 2 * (id / squares_x) + (in_pair >= even_row ? 1 : 0);
  *x = in_pair >= even_row ? 2 * (in_pair - even_row) : 2 * in_pair + 1;
}

// The marker in square (x, y), or -1 (a black square, or outside the board).
int MarkerInSquare(int squares_x, int x, int y) {
  if (x < 0 || y < 0 || x >= squares_x || x % 2 == y % 2) return -1;
  return (y / 2) * squares_x + (y % 2 ? squares_x / 2 : 0) + x / 2;
}

struct LayoutFit {
  int fitting = 0;    // neighbouring markers where the layout puts them
  int misplaced = 0;  // and elsewhere
};

// How well the markers found fit the layout of a board `squares_x` squares across whose
// markers are `marker_fraction` of a square: for each marker, its own homography (its
// four corners) predicts where the layout puts each marker within two squares of it;
// one found within 0.35 of their distance of the prediction fits. On the right board
// the prediction errs by a few percent of the distance; on a board of another width
// the layout's neighbour is at least a square (0.5 of the distance) from the prediction.
// Markers with ids of `markers` or more are left out.
LayoutFit FitLayout(int squares_x, int markers, double marker_fraction,
                    const std::vector<std::vector<cv::Point2f>>& corners, const std::vector<int>& ids) {
  std::vector<int> found(markers, -1);
  for (size_t k = 0; k < ids.size(); ++k)
    if (ids[k] >= 0 && ids[k] < markers) found[ids[k]] = static_cast<int>(k);
  const double d = (1 - marker_fraction) / 2;
  const auto centre = [&](int k) {
    cv::Point2f c(0, 0);
    for (const auto& p : corners[k]) c += p;
    return cv::Point2d(c.x / 4, c.y / 4);
  };
  LayoutFit fit;
  for (size_t k = 0; k < ids.size(); ++k) {
    if (ids[k] < 0 || ids[k] >= markers || found[ids[k]] != static_cast<int>(k) || corners[k].size() != 4) continue;
    int x = 0, y = 0;
    MarkerSquare(squares_x, ids[k], &x, &y);
    const std::vector<cv::Point2f> board = {{x + static_cast<float>(d), y + static_cast<float>(d)},
                                            {x + 1 - static_cast<float>(d), y + static_cast<float>(d)},
                                            {x + 1 - static_cast<float>(d), y + 1 - static_cast<float>(d)},
                                            {x + static_cast<float>(d), y + 1 - static_cast<float>(d)}};
    const cv::Mat h = cv::getPerspectiveTransform(board, corners[k]);
    if (h.empty() || !cv::checkRange(h)) continue;
    const cv::Point2d own = centre(static_cast<int>(k));
    for (int dy = -2; dy <= 2; ++dy)
      for (int dx = -2; dx <= 2; ++dx) {
        const int other = MarkerInSquare(squares_x, x + dx, y + dy);
        if ((dx == 0 && dy == 0) || other < 0 || other >= markers || found[other] < 0) continue;
        std::vector<cv::Point2d> in = {{x + dx + 0.5, y + dy + 0.5}}, out;
        cv::perspectiveTransform(in, out, h);
        const double distance = cv::norm(out[0] - own), error = cv::norm(out[0] - centre(found[other]));
        if (!std::isfinite(distance) || !std::isfinite(error)) continue;
        (error < 0.35 * distance ? fit.fitting : fit.misplaced)++;
      }
  }
  return fit;
}

// Throws flexvi::Error when the markers found (before OpenCV's refinement, which looks
// for markers where the given layout expects them) do not fit the board's size: ids
// beyond its markers, or neighbours misplaced. Interpolated from a wrong layout, the
// corners get other corners' ids and a calibration an RMS of hundreds of pixels.
void RequireMarkersFitBoard(const Pattern& pattern, const std::vector<std::vector<cv::Point2f>>& corners,
                            const std::vector<int>& ids, int dictionary_size) {
  const int squares_x = pattern.columns + 1, squares_y = pattern.rows + 1;
  const int markers = squares_x * squares_y / 2;
  const double fraction = pattern.marker / pattern.spacing;
  int beyond = 0, max_id = -1;
  for (const int id : ids) {
    beyond += id >= markers;
    max_id = std::max(max_id, id);
  }
  // False markers (a random id) are rare: one is no evidence of a wrong size.
  const bool ids_beyond = beyond >= 2 && beyond * 10 >= static_cast<int>(ids.size());
  const LayoutFit given = FitLayout(squares_x, markers, fraction, corners, ids);
  const bool misplaced = given.misplaced >= 4 && given.misplaced > given.fitting;
  if (!ids_beyond && !misplaced) return;
  const std::string name = "charuco:" + std::to_string(squares_x) + "x" + std::to_string(squares_y);
  // Which width fits (the rows only bound the ids): the transposed size first.
  const auto fits = [&](const LayoutFit& f) { return f.fitting >= 4 && f.misplaced * 10 <= f.fitting; };
  const auto rows_for = [&](int width, int preferred) {
    int rows = preferred;
    if (width * rows / 2 <= max_id) rows = (2 * (max_id + 1) + width - 1) / width;
    return std::max(rows, 3);
  };
  std::string hint;
  const int transposed_markers = squares_y * squares_x / 2;
  if (max_id < transposed_markers &&
      fits(FitLayout(squares_y, transposed_markers, fraction, corners, ids))) {
    hint = ": the markers fit charuco:" + std::to_string(squares_y) + "x" + std::to_string(squares_x) +
           ", the size transposed (COLSxROWS is squares across, then down)";
  } else {
    int best = 0, best_fitting = 0;
    for (int width = 3; width <= 100; ++width) {
      const LayoutFit f = FitLayout(width, dictionary_size, fraction, corners, ids);
      if (fits(f) && f.fitting > best_fitting) best = width, best_fitting = f.fitting;
    }
    if (best > 0 && (best != squares_x || ids_beyond))
      hint = ": they fit a board " + std::to_string(best) + " squares across (e.g. charuco:" + std::to_string(best) +
             "x" + std::to_string(rows_for(best, squares_y)) + ")";
    else
      hint = ": check the board's size (COLSxROWS is squares across, then down)";
  }
  if (ids_beyond)
    throw Error("the markers found have ids up to " + std::to_string(max_id) + ", but " + name + " has " +
                std::to_string(markers) + " markers (ids 0-" + std::to_string(markers - 1) + ")" + hint);
  throw Error("the markers found are not where " + name + " places them (" + std::to_string(given.misplaced) + " of " +
              std::to_string(given.misplaced + given.fitting) + " neighbours misplaced)" + hint);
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
    RequireMarkersFitBoard(pattern, marker_corners, marker_ids, ArucoDictionarySize(pattern.dictionary));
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

int MinCharucoPixelsPerSquare(const Pattern& pattern) {
  const auto board = MakeBoard(pattern);
  // A marker is drawn floor(its side in pixels) wide, its modules (the code and a black
  // border) at least a pixel each, with a pixel to spare for the rounding.
  const double modules = board->dictionary->markerSize + 2;
  const double least = std::ceil((modules + 1) * pattern.spacing / pattern.marker);
  return static_cast<int>(std::min(1e9, std::max(8.0, least)));
}

cv::Mat DrawCharucoBoard(const Pattern& pattern, int pixels_per_square, int margin_px) {
  const int least = MinCharucoPixelsPerSquare(pattern);
  Require(pixels_per_square >= least && margin_px >= 0,
          "cannot draw " + pattern.ToString() + " at " + std::to_string(pixels_per_square) +
              " pixels a square: its markers need at least " + std::to_string(least) +
              " (8 a square and a pixel a marker module)");
  const auto board = MakeBoard(pattern);
  const double w = (pattern.columns + 1.0) * pixels_per_square + 2.0 * margin_px;
  const double h = (pattern.rows + 1.0) * pixels_per_square + 2.0 * margin_px;
  Require(w * h <= 4e8, "the board image would be too large");
  cv::Mat image;
  board->draw(cv::Size(static_cast<int>(w), static_cast<int>(h)), image, margin_px, 1);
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
