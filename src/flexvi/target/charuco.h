// ChArUco boards (OpenCV's aruco module, the API of OpenCV 4.6): detection of the corners
// with their ids, and the board's image for printing and rendering. The aruco headers stay
// in charuco.cc.
#pragma once

#include <string>

#include "flexvi/target/detect.h"
#include "flexvi/target/pattern.h"

namespace cv {
class Mat;
}

namespace flexvi {

// The number of markers of OpenCV's predefined dictionary `name` (e.g. "DICT_5X5_100"),
// 0 for a name that is not one.
int ArucoDictionarySize(const std::string& name);

// Markers (cv::aruco::detectMarkers, refineDetectedMarkers), the corners between them
// (interpolateCornersCharuco: each from the homography of its neighbouring markers, then
// cornerSubPix in a window that keeps clear of the markers; its half-pixel shift undone),
// then the point-symmetry
// refinement (options.symmetric_refinement) in a window that stays inside the squares'
// white margins. Found when at least options.min_corners corners, not all on one line.
Detection DetectCharuco(const cv::Mat& grey, const Pattern& pattern, const DetectorOptions& options);

// The fewest pixels a square DrawCharucoBoard draws `pattern` with: 8, and more where
// its markers would otherwise get less than a pixel a module (OpenCV's drawing asserts).
int MinCharucoPixelsPerSquare(const Pattern& pattern);

// The board as an 8-bit image, `pixels_per_square` pixels a square (its side must be a
// whole number of pixels), and a white margin of `margin_px` around it: OpenCV's drawing
// (CharucoBoard::draw), the board frame's origin at the top-left pixel's corner. Throws
// flexvi::Error below MinCharucoPixelsPerSquare or over 4e8 pixels.
cv::Mat DrawCharucoBoard(const Pattern& pattern, int pixels_per_square, int margin_px);

// The board as SVG, in the pattern's unit (mm, cm, m, in are given as such; other units
// as mm), one rectangle per black square and per black module of each marker, with a
// margin of one square.
std::string CharucoBoardSvg(const Pattern& pattern);

}  // namespace flexvi
