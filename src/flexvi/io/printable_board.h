// Printable targets: a chessboard drawn at an exact scale (PNG) or in millimetres (SVG), and
// the PNG's physical resolution (its pHYs chunk), so that a printer keeps the scale.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "flexvi/target/pattern.h"

namespace flexvi {

// The largest printable board flexvi draws (any kind), in pixels: 400 megapixels.
inline constexpr double kMaxBoardPixels = 4e8;

// The squares (tags) a printed board may have: 1 mm to 1 m. A 4 nm board was written to
// an SVG (issue 24 round 3); no printer makes one, nor a board with metre-sized squares.
inline constexpr double kMinPrintedSquareMm = 1;
inline constexpr double kMaxPrintedSquareMm = 1000;

// Throws flexvi::Error unless the pattern's square (a chessboard's or ChArUco board's) or
// tag (an AprilGrid's) is kMinPrintedSquareMm..kMaxPrintedSquareMm in its unit.
void RequirePrintableSquare(const Pattern& pattern);

// A chessboard pattern's (columns + 1) x (rows + 1) squares, the top-left one black, on a
// white margin of one square, `pixels_per_unit` pixels a unit of the pattern: the squares
// keep their exact size (20 mm at 300 dpi: 236.22 pixels), an edge inside a pixel shaded by
// the part of the pixel that is black. Throws flexvi::Error for another kind of pattern or a
// square below 8 pixels.
cv::Mat DrawChessboard(const Pattern& pattern, double pixels_per_unit);

// The same board as SVG, width, height and drawing in millimetres (the pattern's unit
// converted: um, mm, cm, dm, m, in, ft), one rectangle a black square.
std::string ChessboardSvg(const Pattern& pattern);

// The pattern's unit in millimetres; throws flexvi::Error for a unit that is not a length
// flexvi knows, saying that a board to print needs one.
double MillimetresPerUnit(const Pattern& pattern);

// `png` (a PNG file's bytes) with a pHYs chunk of `dpi` (pixels a metre, rounded, as PNG
// stores it) after its IHDR, replacing one it had. Throws flexvi::Error when `png` is not a
// PNG.
std::string PngWithDpi(const std::string& png, double dpi);

// The dpi a PNG's pHYs chunk gives (its pixels a metre along x); 0 when it has none or its
// unit is not the metre.
double PngDpi(const std::string& png);

}  // namespace flexvi
