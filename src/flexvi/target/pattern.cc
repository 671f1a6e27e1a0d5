#include "flexvi/target/pattern.h"

#include <algorithm>
#include <cctype>
#include <cstdio>

#include "flexvi/core/error.h"
#include "flexvi/core/text.h"
#include "flexvi/target/aprilgrid.h"
#include "flexvi/target/charuco.h"

namespace flexvi {

namespace {

// "12.5mm" -> 12.5, "mm"; false for anything else.
bool ParseLength(const std::string& text, double* value, std::string* unit) {
  size_t unit_start = 0;
  while (unit_start < text.size() && ((text[unit_start] >= '0' && text[unit_start] <= '9') || text[unit_start] == '.'))
    ++unit_start;
  const std::string number = text.substr(0, unit_start);
  *unit = text.substr(unit_start);
  return !number.empty() && std::count(number.begin(), number.end(), '.') <= 1 && number.back() != '.' &&
         std::all_of(unit->begin(), unit->end(), [](char ch) { return std::isalpha(static_cast<unsigned char>(ch)); }) &&
         ParseFiniteDouble(number, value) && *value <= 1e6;
}

// "a:b:c" -> {"a", "b", "c"} (empty fields kept).
std::vector<std::string> SplitAtColons(const std::string& text) {
  std::vector<std::string> parts;
  for (size_t start = 0;;) {
    const size_t colon = text.find(':', start);
    parts.push_back(text.substr(start, colon == std::string::npos ? std::string::npos : colon - start));
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  return parts;
}

// "COLSxROWS" of digits only, each at most `max`.
bool ParseGridSize(const std::string& text, long max, long* columns, long* rows) {
  const size_t x = text.find('x');
  if (x == std::string::npos) return false;
  const std::string c = text.substr(0, x), r = text.substr(x + 1);
  auto digits = [](const std::string& s) {
    return !s.empty() && std::all_of(s.begin(), s.end(), [](char ch) { return ch >= '0' && ch <= '9'; });
  };
  return digits(c) && digits(r) && ParseBoundedInt(c, 0, max, columns) && ParseBoundedInt(r, 0, max, rows);
}

Pattern ParseCharuco(const std::string& text) {
  const std::string form = " is not of the form charuco:COLSxROWS:SQUARE[unit]:MARKER[unit]:DICT (squares across "
                           "and down, e.g. charuco:11x8:20:15:DICT_5X5_100)";
  const std::vector<std::string> parts = SplitAtColons(text);
  Require(parts.size() == 5, "pattern " + Quote(text) + form);
  long c = 0, r = 0;
  Require(ParseGridSize(parts[1], 100, &c, &r),
          "pattern " + Quote(text) + form + "; at most 100 squares a side");
  Require(c >= 3 && r >= 3, "pattern " + Quote(text) + ": a ChArUco board needs at least 3 x 3 squares");
  Pattern p;
  p.kind = PatternKind::kCharuco;
  p.columns = static_cast<int>(c) - 1;
  p.rows = static_cast<int>(r) - 1;
  std::string square_unit, marker_unit;
  Require(ParseLength(parts[2], &p.spacing, &square_unit) && ParseLength(parts[3], &p.marker, &marker_unit),
          "pattern " + Quote(text) + form + "; sizes are numbers up to 1e6");
  Require(square_unit.empty() || marker_unit.empty() || square_unit == marker_unit,
          "pattern " + Quote(text) + ": the square and the marker are in one unit");
  if (!square_unit.empty()) p.unit = square_unit;
  if (!marker_unit.empty()) p.unit = marker_unit;
  Require(p.spacing > 0 && p.marker > 0 && p.marker < p.spacing,
          "pattern " + Quote(text) + ": the marker must be smaller than the square, both positive");
  p.dictionary = parts[4];
  const int markers = ((p.columns + 1) * (p.rows + 1)) / 2;
  const int capacity = ArucoDictionarySize(p.dictionary);
  Require(capacity > 0, "pattern " + Quote(text) + ": unknown dictionary " + Quote(p.dictionary) +
                            " (OpenCV's names, e.g. DICT_4X4_50, DICT_5X5_100, DICT_6X6_250, DICT_APRILTAG_36h11)");
  Require(markers <= capacity, "pattern " + Quote(text) + ": " + std::to_string(markers) + " markers but " +
                                   p.dictionary + " has " + std::to_string(capacity));
  return p;
}

Pattern ParseAprilGrid(const std::string& text) {
  const std::string form = " is not of the form aprilgrid:COLSxROWS:TAG[unit]:SPACING (tags across and down, the "
                           "tag's side, the gap between tags as a fraction of it, e.g. aprilgrid:6x6:88mm:0.3)";
  const std::vector<std::string> parts = SplitAtColons(text);
  Require(parts.size() == 4, "pattern " + Quote(text) + form);
  long c = 0, r = 0;
  Require(ParseGridSize(parts[1], 100, &c, &r),
          "pattern " + Quote(text) + form + "; at most 100 tags a side");
  Require(c >= 1 && r >= 1 && c * r >= 2, "pattern " + Quote(text) + ": an AprilGrid needs at least 2 tags");
  Require(c * r <= kAprilTag36h11Codes, "pattern " + Quote(text) + ": " + std::to_string(c * r) +
                                            " tags but the family 36h11 has " + std::to_string(kAprilTag36h11Codes));
  Pattern p;
  p.kind = PatternKind::kAprilGrid;
  p.columns = 2 * static_cast<int>(c);
  p.rows = 2 * static_cast<int>(r);
  std::string unit, ratio_unit;
  Require(ParseLength(parts[2], &p.spacing, &unit) && p.spacing > 0,
          "pattern " + Quote(text) + form + "; the tag size is a positive number up to 1e6");
  Require(ParseLength(parts[3], &p.tag_spacing, &ratio_unit) && ratio_unit.empty() && p.tag_spacing > 0 &&
              p.tag_spacing <= 1,
          "pattern " + Quote(text) + ": the spacing is the gap between tags as a fraction of the tag's side, "
          "in (0, 1] (Kalibr's tagSpacing, e.g. 0.3)");
  if (!unit.empty()) p.unit = unit;
  return p;
}

}  // namespace

Pattern Pattern::Parse(const std::string& text) {
  // Parsed by hand (not std::regex, whose matcher recurses per character and overflows
  // the stack on long input), with every number bounded.
  const std::string form =
      " is not of the form kind:COLSxROWS:SPACING[unit] (e.g. chessboard:9x7:20), "
      "kind one of chessboard, circles, acircles, charuco, aprilgrid";
  Require(text.size() <= 64, "pattern " + Quote(text) + " is too long (" + std::to_string(text.size()) +
                                 " characters, at most 64): give kind:COLSxROWS:SPACING[unit], e.g. chessboard:9x7:20");
  const size_t colon1 = text.find(':');
  const size_t colon2 = colon1 == std::string::npos ? colon1 : text.find(':', colon1 + 1);
  Require(colon2 != std::string::npos, "pattern " + Quote(text) + form);
  const std::string kind = text.substr(0, colon1);
  if (kind == "charuco") return ParseCharuco(text);
  if (kind == "aprilgrid") return ParseAprilGrid(text);
  const std::string size = text.substr(colon1 + 1, colon2 - colon1 - 1);
  const std::string rest = text.substr(colon2 + 1);
  Pattern p;
  if (kind == "chessboard") p.kind = PatternKind::kChessboard;
  else if (kind == "circles") p.kind = PatternKind::kCirclesSymmetric;
  else if (kind == "acircles") p.kind = PatternKind::kCirclesAsymmetric;
  else throw Error("pattern " + Quote(text) + form);
  const size_t x = size.find('x');
  Require(x != std::string::npos, "pattern " + Quote(text) + form);
  auto digits = [](const std::string& s) {
    return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
  };
  const std::string cols = size.substr(0, x), rows = size.substr(x + 1);
  Require(digits(cols) && digits(rows), "pattern " + Quote(text) + form);
  long c = 0, r = 0;
  Require(ParseBoundedInt(cols, 0, kMaxPointsPerSide, &c) && ParseBoundedInt(rows, 0, kMaxPointsPerSide, &r),
          "pattern " + Quote(text) + ": at most " + std::to_string(kMaxPointsPerSide) +
              " points along a side");
  p.columns = static_cast<int>(c);
  p.rows = static_cast<int>(r);
  size_t unit_start = 0;
  while (unit_start < rest.size() && ((rest[unit_start] >= '0' && rest[unit_start] <= '9') || rest[unit_start] == '.'))
    ++unit_start;
  const std::string spacing = rest.substr(0, unit_start), unit = rest.substr(unit_start);
  Require(!spacing.empty() && std::count(spacing.begin(), spacing.end(), '.') <= 1 && spacing.back() != '.' &&
              std::all_of(unit.begin(), unit.end(), [](char ch) { return std::isalpha(static_cast<unsigned char>(ch)); }),
          "pattern " + Quote(text) + form);
  Require(ParseFiniteDouble(spacing, &p.spacing) && p.spacing <= 1e6,
          "pattern " + Quote(text) + ": the spacing must be a number up to 1e6");
  if (!unit.empty()) p.unit = unit;
  Require(p.columns >= 2 && p.rows >= 2, "pattern " + Quote(text) + " needs at least 2 x 2 points");
  // OpenCV's chessboard detectors (classic and sector-based) refuse fewer.
  Require(p.kind != PatternKind::kChessboard || (p.columns >= 3 && p.rows >= 3),
          "pattern " + Quote(text) + ": a chessboard needs at least 3 x 3 inner corners (a 4 x 4-square board)");
  Require(p.spacing > 0, "pattern " + Quote(text) + " needs a positive spacing");
  return p;
}

std::string Pattern::KindName() const {
  switch (kind) {
    case PatternKind::kChessboard: return "chessboard";
    case PatternKind::kCirclesSymmetric: return "circles";
    case PatternKind::kCirclesAsymmetric: return "acircles";
    case PatternKind::kCharuco: return "charuco";
    case PatternKind::kAprilGrid: return "aprilgrid";
  }
  return "?";
}

std::string Pattern::ToString() const {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%g", spacing);
  if (kind == PatternKind::kCharuco) {
    char marker_text[32];
    std::snprintf(marker_text, sizeof(marker_text), "%g", marker);
    return "charuco:" + std::to_string(columns + 1) + "x" + std::to_string(rows + 1) + ":" + buf + unit + ":" +
           marker_text + ":" + dictionary;
  }
  if (kind == PatternKind::kAprilGrid) {
    char ratio[32];
    std::snprintf(ratio, sizeof(ratio), "%g", tag_spacing);
    return "aprilgrid:" + std::to_string(TagColumns()) + "x" + std::to_string(TagRows()) + ":" + buf + unit + ":" +
           ratio;
  }
  return KindName() + ":" + std::to_string(columns) + "x" + std::to_string(rows) + ":" + buf +
         unit;
}

Eigen::Vector3d Pattern::Point(int index) const {
  const int c = index % columns, r = index / columns;
  if (kind == PatternKind::kCirclesAsymmetric)  // OpenCV's layout for asymmetric grids.
    return Eigen::Vector3d((2 * c + r % 2) * spacing, r * spacing, 0.0);
  if (kind == PatternKind::kAprilGrid)  // Kalibr's: 2 x 2 corners a tag, tag 0 at the origin.
    return Eigen::Vector3d(((c / 2) * (1 + tag_spacing) + c % 2) * spacing,
                           ((r / 2) * (1 + tag_spacing) + r % 2) * spacing, 0.0);
  if (kind == PatternKind::kCharuco)  // OpenCV's frame: origin at the board's outer corner.
    return Eigen::Vector3d((c + 1) * spacing, (r + 1) * spacing, 0.0);
  return Eigen::Vector3d(c * spacing, r * spacing, 0.0);
}

std::vector<Eigen::Vector3d> Pattern::Points() const {
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < NumPoints(); ++i) points.push_back(Point(i));
  return points;
}

}  // namespace flexvi
