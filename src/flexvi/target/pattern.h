// Calibration targets: which pattern, its size and spacing, and its points in the
// target frame (x along a row of the pattern, y down its columns, z = 0 on the board,
// so z points into the board, away from a camera that sees its front).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace flexvi {

enum class PatternKind {
  kChessboard,          // inner corners of a chessboard
  kCirclesSymmetric,    // a grid of circles, rows aligned
  kCirclesAsymmetric,   // OpenCV's asymmetric circle grid (alternate rows shifted)
  kCharuco,             // OpenCV's ChArUco board: a chessboard with ArUco markers in its
                        // white squares; its corners carry ids, views may be partial
  kAprilGrid,           // Kalibr's AprilGrid: AprilTags 36h11 with corner squares; 4 corners
                        // a tag, with ids, views may be partial
};

struct Pattern {
  // Parse refuses larger grids (OpenCV's detectors are unusable far below this).
  static constexpr int kMaxPointsPerSide = 1000;
  PatternKind kind = PatternKind::kChessboard;
  int columns = 0;       // points along a row (inner corners for a chessboard)
  int rows = 0;          // points along a column
  double spacing = 0.0;  // distance between neighbouring points, in `unit`
  std::string unit = "mm";
  // ChArUco only: `columns` x `rows` are its inner corners, i.e. (squares across - 1) x
  // (squares down - 1); `spacing` is the square's side.
  double marker = 0.0;     // the markers' side, in `unit`
  std::string dictionary;  // OpenCV's predefined dictionary, e.g. "DICT_5X5_100"
  // AprilGrid only: `columns` x `rows` are its corners, i.e. (2 tags across) x (2 tags
  // down); `spacing` is the tag's side (outside of its black border) and `tag_spacing`
  // the gap between tags as a fraction of it (Kalibr's tagSpacing).
  double tag_spacing = 0.0;
  int TagColumns() const { return columns / 2; }
  int TagRows() const { return rows / 2; }

  // Parses "kind:COLSxROWS:SPACING[unit]", e.g. "chessboard:9x7:20" or
  // "circles:4x11:15mm"; kinds: chessboard, circles, acircles. The unit defaults to mm.
  // ChArUco: "charuco:COLSxROWS:SQUARE[unit]:MARKER[unit]:DICT" with COLS x ROWS squares
  // (at least 3 x 3), e.g. "charuco:11x8:20:15:DICT_5X5_100" (docs/conventions.md).
  // AprilGrid: "aprilgrid:COLSxROWS:TAG[unit]:SPACING" with COLS x ROWS tags of family
  // 36h11, e.g. "aprilgrid:6x6:88mm:0.3" (Kalibr's tagCols, tagRows, tagSize, tagSpacing).
  // Throws flexvi::Error with the expected form on a malformed string, more than 64
  // characters, a side over kMaxPointsPerSide or a spacing over 1e6.
  static Pattern Parse(const std::string& text);
  std::string ToString() const;
  std::string KindName() const;
  int NumPoints() const { return columns * rows; }
  // Whether detections carry ids and may hold part of the points (ChArUco, AprilGrid).
  bool HasIds() const { return kind == PatternKind::kCharuco || kind == PatternKind::kAprilGrid; }
  // Whether the board's printed face is seen from +z (AprilGrid: Kalibr's frame, x right
  // and y up on the print) rather than from -z (every other pattern: y down the print).
  bool FaceTowardsPlusZ() const { return kind == PatternKind::kAprilGrid; }
  // Point i of the pattern in the target frame, in `unit`.
  Eigen::Vector3d Point(int index) const;
  std::vector<Eigen::Vector3d> Points() const;
};

}  // namespace flexvi
