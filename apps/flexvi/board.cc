// flexvi board: a printable target (chessboard, ChArUco, AprilGrid), PNG at a given
// resolution (stored in the file) or SVG.
#include <cmath>
#include <cstdio>
#include <memory>


#include "common.h"
#include "flexvi/core/error.h"
#include "flexvi/core/output_set.h"
#include "flexvi/core/text.h"
#include "flexvi/image/image_codec.h"
#include "flexvi/io/printable_board.h"
#include "flexvi/io/stereo_yaml.h"
#include "flexvi/target/aprilgrid.h"
#include "flexvi/target/charuco.h"

namespace flexvi::app {

namespace {


struct BoardArgs {
  std::string pattern;
  std::string output;
  double dpi = 300;
};

std::string Num(const char* format, double value) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, value);
  return buf;
}

bool EndsWith(const std::string& s, const std::string& end) {
  return s.size() >= end.size() && s.compare(s.size() - end.size(), end.size(), end) == 0;
}

// A chessboard: the squares at their exact size (PNG: shaded edges, its dpi in pHYs; SVG in mm).
void RunChessboard(const BoardArgs& a, const Pattern& pattern) {
  const bool svg = EndsWith(a.output, ".svg");
  Require(svg || EndsWith(a.output, ".png"), "the output must be a .png or .svg file: " + Quote(a.output));
  OutputSet outputs;
  outputs.AddFile(a.output);
  const double mm = pattern.spacing * MillimetresPerUnit(pattern);
  const std::string squares = std::to_string(pattern.columns + 1) + " x " + std::to_string(pattern.rows + 1);
  if (svg) {
    outputs.Write(a.output, ChessboardSvg(pattern));
    outputs.Commit();
    std::printf("written %s: %s, %s squares of %g mm (print at 100%%)\n", a.output.c_str(),
                pattern.ToString().c_str(), squares.c_str(), mm);
    return;
  }
  const double px = mm / 25.4 * a.dpi;
  const cv::Mat image = DrawChessboard(pattern, px / pattern.spacing);
  std::vector<uchar> png;
  EncodeImage(".png", image, &png);
  outputs.Write(a.output, PngWithDpi(std::string(png.begin(), png.end()), a.dpi));
  outputs.Commit();
  std::printf("written %s: %s, %s squares, %d x %d pixels, %.2f pixels a square = %g mm at %g dpi (print at 100%%)\n",
              a.output.c_str(), pattern.ToString().c_str(), squares.c_str(), image.cols, image.rows, px, mm, a.dpi);
}

void Run(const BoardArgs& a) {
  const Pattern pattern = Pattern::Parse(a.pattern);
  Require(pattern.kind == PatternKind::kCharuco || pattern.kind == PatternKind::kAprilGrid ||
              pattern.kind == PatternKind::kChessboard,
          "flexvi board draws chessboards (chessboard:COLSxROWS:SQUARE, inner corners), ChArUco boards "
          "(charuco:COLSxROWS:SQUARE:MARKER:DICT) and AprilGrids (aprilgrid:COLSxROWS:TAG:SPACING)");
  RequirePrintableSquare(pattern);
  if (pattern.kind == PatternKind::kChessboard) return RunChessboard(a, pattern);
  const bool april = pattern.kind == PatternKind::kAprilGrid;
  const bool svg = EndsWith(a.output, ".svg");
  Require(svg || EndsWith(a.output, ".png"), "the output must be a .png or .svg file: " + Quote(a.output));
  OutputSet outputs;
  outputs.AddFile(a.output);
  const double square_in = pattern.spacing * MetresPerUnit(pattern.unit) / 0.0254;
  if (svg) {
    outputs.Write(a.output, april ? AprilGridSvg(pattern) : CharucoBoardSvg(pattern));
    outputs.Commit();
    std::printf("written %s: %s, %s %g %s (print at 100%%)\n", a.output.c_str(), pattern.ToString().c_str(),
                april ? "tags" : "squares", pattern.spacing, pattern.unit.c_str());
    return;
  }
  // Sizes in pixels are worked out in double and checked before any is made an int (a
  // 100 x 100-square board of 1e6 mm squares at 10000 dpi is 4e10 pixels a side).
  const auto require_image_size = [&](double width, double height) {
    Require(width * height <= kMaxBoardPixels,
            "at " + Num("%g", a.dpi) + " dpi the board would be " + Num("%.0f", width) + " x " + Num("%.0f", height) + " pixels (" +
                Num("%.0f", width * height / 1e6) + " megapixels, at most " + Num("%.0f", kMaxBoardPixels / 1e6) +
                "): give a lower --dpi, or write an SVG (-o board.svg), which prints at any size");
  };
  if (april) {
    // The scale exact: edges inside a pixel are shaded (a 36h11 module is a tenth of a tag).
    const double px_per_unit = a.dpi / 0.0254 * MetresPerUnit(pattern.unit);
    const double tag_px = px_per_unit * pattern.spacing;
    Require(tag_px >= 40, "at " + Num("%g", a.dpi) + " dpi a tag would be " + Num("%.1f", tag_px) +
                              " pixels: give a higher --dpi (at least 40 pixels a tag)");
    const BoardRect e = AprilGridExtent(pattern);
    require_image_size((e.x1 - e.x0) * px_per_unit + 2 * tag_px, (e.y1 - e.y0) * px_per_unit + 2 * tag_px);
    const int margin = static_cast<int>(std::lround(tag_px));
    const cv::Mat image = DrawAprilGrid(pattern, px_per_unit, margin);
    std::vector<uchar> png;
    EncodeImage(".png", image, &png);
    outputs.Write(a.output, PngWithDpi(std::string(png.begin(), png.end()), a.dpi));
    outputs.Commit();
    std::printf("written %s: %s, %d x %d pixels, %.1f pixels a tag (%g %s at %g dpi; print at 100%%)\n",
                a.output.c_str(), pattern.ToString().c_str(), image.cols, image.rows, tag_px, pattern.spacing,
                pattern.unit.c_str(), a.dpi);
    return;
  }
  // A whole number of pixels a square, so that every square is alike; the printed square
  // is that many pixels at the given dpi.
  const double square_px = square_in * a.dpi;
  require_image_size((pattern.columns + 1) * square_px, (pattern.rows + 1) * square_px);
  const int px = static_cast<int>(std::lround(square_px));
  const int least = MinCharucoPixelsPerSquare(pattern);
  Require(px >= least, "at " + Num("%g", a.dpi) + " dpi a square would be " + std::to_string(px) + " pixels and a marker " +
                           Num("%.1f", px * pattern.marker / pattern.spacing) + ": give a higher --dpi (at least " +
                           std::to_string(least) + " pixels a square, for 8 a square and a pixel a marker module)");
  const cv::Mat image = DrawCharucoBoard(pattern, px, px);
  std::vector<uchar> png;
  EncodeImage(".png", image, &png);
  outputs.Write(a.output, PngWithDpi(std::string(png.begin(), png.end()), a.dpi));
  outputs.Commit();
  const double printed = px / a.dpi * 0.0254 / MetresPerUnit(pattern.unit);
  std::printf("written %s: %s, %d x %d pixels, %d pixels a square = %.4g %s at %g dpi (%.3f%% from %g)\n",
              a.output.c_str(), pattern.ToString().c_str(), image.cols, image.rows, px, printed, pattern.unit.c_str(),
              a.dpi, 100 * (printed / pattern.spacing - 1), pattern.spacing);
}

}  // namespace

void AddBoard(CLI::App* app) {
  auto args = std::make_shared<BoardArgs>();
  auto* cmd = app->add_subcommand("board", "draw a printable chessboard, ChArUco board or AprilGrid (PNG or SVG)");
  cmd->add_option("pattern", args->pattern, "chessboard:COLSxROWS:SQUARE[unit], charuco:COLSxROWS:SQUARE[unit]:MARKER[unit]:DICT or aprilgrid:COLSxROWS:TAG[unit]:SPACING")->required();
  cmd->add_option("-o,--output", args->output, "board.png or board.svg")->required();
  cmd->add_option("--dpi", args->dpi, "PNG: printer resolution (written into the PNG)")->check(CLI::Range(10.0, 10000.0))->capture_default_str();
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
