// AprilGrid boards (Kalibr's): AprilTags of the family 36h11 with a black border two
// modules wide (10 x 10 modules a tag), in a grid with gaps of `tag_spacing` x the tag's
// side, and a black square of the gap's size diagonally at every tag corner, so that each
// tag corner is an X-junction like a chessboard corner. Detection uses Debian's
// libapriltag (AprilRobotics' AprilTag 3), whose headers stay in aprilgrid.cc.
// Ids and frame: Kalibr's (docs/conventions.md, AprilGrid boards).
#pragma once

#include <string>
#include <vector>

#include "flexvi/target/detect.h"
#include "flexvi/target/pattern.h"

namespace cv {
class Mat;
}

namespace flexvi {

// Codes of the family 36h11 (the most tags a grid can have).
constexpr int kAprilTag36h11Codes = 587;

// A black rectangle of the board's face in the board frame (Kalibr's: x right, y up on
// the print), in the pattern's unit: [x0, x1] x [y0, y1].
struct BoardRect {
  double x0, y0, x1, y1;
};

// The black parts of the board: per tag its border and data modules (one rectangle per
// black module, none overlapping), and the corner squares.
std::vector<BoardRect> AprilGridBlackRects(const Pattern& pattern);
// The extent of the board's black parts (corner squares included): [x0, x1] x [y0, y1].
BoardRect AprilGridExtent(const Pattern& pattern);

// Tags (AprilTag 3 on the image with its black parts shrunk by a pixel, so that
// the corner squares no longer touch the tags: AprilTag 3 needs an unbroken white ring
// around each tag), each tag's 4 corners with Kalibr's ids, then cornerSubPix and the
// point-symmetry refinement (options.symmetric_refinement) on the image itself, in a
// window inside the black border and the corner square. Found when at least
// options.min_corners corners.
Detection DetectAprilGrid(const cv::Mat& grey, const Pattern& pattern, const DetectorOptions& options);

// The board as an 8-bit image as printed (y up: tag 0 bottom left), `pixels_per_unit`
// pixels a unit of the pattern, with a white margin of `margin_px` around the black parts.
// Edges that fall inside a pixel are shaded by the area covered (at 10 pixels a tag's
// module or more, whole modules are not needed for an exact scale).
cv::Mat DrawAprilGrid(const Pattern& pattern, double pixels_per_unit, int margin_px);

// The board as SVG, in the pattern's unit (mm, cm, in as such; other units as mm), a
// margin of one tag.
std::string AprilGridSvg(const Pattern& pattern);

// Fills `image` (8-bit, white) with the board's black parts in grey `black`, with pixel
// (u, v) covering [u, u + 1] x [v, v + 1] of the board point (x, y) = ((u, v) - origin_px)
// / pixels_per_unit, i.e. image rows follow the board's y (no flip). Coverage-weighted.
void FillAprilGrid(const Pattern& pattern, double pixels_per_unit, double origin_u, double origin_v, int black,
                   cv::Mat* image);

}  // namespace flexvi
