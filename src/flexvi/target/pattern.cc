#include "flexvi/target/pattern.h"

#include <cstdio>
#include <regex>

#include "flexvi/core/error.h"

namespace flexvi {

Pattern Pattern::Parse(const std::string& text) {
  static const std::regex re(R"(^(chessboard|circles|acircles):(\d+)x(\d+):([0-9]*\.?[0-9]+)([a-zA-Z]*)$)");
  std::smatch m;
  Require(std::regex_match(text, m, re),
          "pattern '" + text +
              "' is not of the form kind:COLSxROWS:SPACING (e.g. chessboard:9x7:20), "
              "kind one of chessboard, circles, acircles");
  Pattern p;
  const std::string kind = m[1];
  p.kind = kind == "chessboard" ? PatternKind::kChessboard
           : kind == "circles"  ? PatternKind::kCirclesSymmetric
                                : PatternKind::kCirclesAsymmetric;
  p.columns = std::stoi(m[2]);
  p.rows = std::stoi(m[3]);
  p.spacing = std::stod(m[4]);
  if (m[5].length() > 0) p.unit = m[5];
  Require(p.columns >= 2 && p.rows >= 2 && p.columns * p.rows >= 4,
          "pattern '" + text + "' needs at least 2 x 2 points");
  Require(p.spacing > 0, "pattern '" + text + "' needs a positive spacing");
  return p;
}

std::string Pattern::KindName() const {
  switch (kind) {
    case PatternKind::kChessboard: return "chessboard";
    case PatternKind::kCirclesSymmetric: return "circles";
    case PatternKind::kCirclesAsymmetric: return "acircles";
  }
  return "?";
}

std::string Pattern::ToString() const {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%g", spacing);
  return KindName() + ":" + std::to_string(columns) + "x" + std::to_string(rows) + ":" + buf +
         unit;
}

Eigen::Vector3d Pattern::Point(int index) const {
  const int c = index % columns, r = index / columns;
  if (kind == PatternKind::kCirclesAsymmetric)  // OpenCV's layout for asymmetric grids.
    return Eigen::Vector3d((2 * c + r % 2) * spacing, r * spacing, 0.0);
  return Eigen::Vector3d(c * spacing, r * spacing, 0.0);
}

std::vector<Eigen::Vector3d> Pattern::Points() const {
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < NumPoints(); ++i) points.push_back(Point(i));
  return points;
}

std::vector<std::pair<int, int>> Pattern::NeighbourPairs() const {
  std::vector<std::pair<int, int>> pairs;
  if (kind == PatternKind::kCirclesAsymmetric) return pairs;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < columns; ++c) {
      const int i = r * columns + c;
      if (c + 1 < columns) pairs.emplace_back(i, i + 1);
      if (r + 1 < rows) pairs.emplace_back(i, i + columns);
    }
  return pairs;
}

}  // namespace flexvi
