#include "flexvi/io/printable_board.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

#include "flexvi/core/error.h"
#include "flexvi/io/stereo_yaml.h"

namespace flexvi {

namespace {

// The parts of the pixel [i, i + 1) (board pixels from the page's edge) that fall into each
// square along one axis: (square index, fraction of the pixel); indices outside
// [0, squares) are the margin.
std::vector<std::pair<int, double>> Overlaps(int i, double margin, double square, int squares) {
  std::vector<std::pair<int, double>> out;
  const double a = (i - margin) / square, b = (i + 1 - margin) / square;  // in squares
  for (int k = static_cast<int>(std::floor(a)); k <= static_cast<int>(std::floor(b)); ++k) {
    const double lo = std::max(a, static_cast<double>(k)), hi = std::min(b, k + 1.0);
    if (hi > lo && k >= 0 && k < squares) out.emplace_back(k, (hi - lo) / (b - a));
  }
  return out;
}

uint32_t Crc32(const unsigned char* data, size_t n, uint32_t crc = 0xffffffffu) {
  static const std::array<uint32_t, 256> table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t k = 0; k < 256; ++k) {
      uint32_t c = k;
      for (int b = 0; b < 8; ++b) c = c & 1 ? 0xedb88320u ^ (c >> 1) : c >> 1;
      t[k] = c;
    }
    return t;
  }();
  for (size_t i = 0; i < n; ++i) crc = table[(crc ^ data[i]) & 0xff] ^ (crc >> 8);
  return crc;
}

uint32_t ReadBigEndian(const std::string& s, size_t at) {
  return (static_cast<uint32_t>(static_cast<unsigned char>(s[at])) << 24) |
         (static_cast<uint32_t>(static_cast<unsigned char>(s[at + 1])) << 16) |
         (static_cast<uint32_t>(static_cast<unsigned char>(s[at + 2])) << 8) |
         static_cast<uint32_t>(static_cast<unsigned char>(s[at + 3]));
}

void AppendBigEndian(uint32_t v, std::string* s) {
  for (int shift = 24; shift >= 0; shift -= 8) s->push_back(static_cast<char>((v >> shift) & 0xff));
}

const char kPngSignature[] = "\x89PNG\r\n\x1a\n";

// Calls f(type, start of the chunk, its data's length) for each chunk; false when `png` is
// not a sequence of whole chunks after the signature.
template <typename F>
bool ForEachChunk(const std::string& png, F f) {
  if (png.size() < 8 || png.compare(0, 8, kPngSignature, 8) != 0) return false;
  size_t at = 8;
  while (at + 12 <= png.size()) {
    const uint32_t length = ReadBigEndian(png, at);
    if (length > png.size() - at - 12) return false;
    f(png.substr(at + 4, 4), at, length);
    at += 12 + length;
  }
  return at == png.size();
}

}  // namespace

double MillimetresPerUnit(const Pattern& pattern) {
  try {
    return 1000 * MetresPerUnit(pattern.unit);
  } catch (const Error&) {
    throw Error("a board to print needs its size in a length unit (um, mm, cm, dm, m, in, ft), not '" +
                pattern.unit + "': e.g. " + pattern.KindName() + ":" + std::to_string(pattern.columns) + "x" +
                std::to_string(pattern.rows) + ":20mm");
  }
}

void RequirePrintableSquare(const Pattern& pattern) {
  const double mm = pattern.spacing * MillimetresPerUnit(pattern);
  const char* what = pattern.kind == PatternKind::kAprilGrid ? "tag" : "square";
  char text[200];
  std::snprintf(text, sizeof(text),
                "a %s of %g mm is not a board to print: give one of %g to %g mm (e.g. "
                "%s:%dx%d:20mm)",
                what, mm, kMinPrintedSquareMm, kMaxPrintedSquareMm,
                pattern.KindName().c_str(), pattern.columns, pattern.rows);
  Require(mm >= kMinPrintedSquareMm && mm <= kMaxPrintedSquareMm, text);
}

cv::Mat DrawChessboard(const Pattern& pattern, double pixels_per_unit) {
  Require(pattern.kind == PatternKind::kChessboard, "only a chessboard pattern is drawn as a chessboard");
  const double square = pattern.spacing * pixels_per_unit;
  Require(square >= 8, "a square would be " + std::to_string(square) +
                           " pixels: give a higher --dpi (at least 8 pixels a square)");
  const int nx = pattern.columns + 1, ny = pattern.rows + 1;  // squares
  const double margin = square;
  // In double before any int: a large board at a high dpi overflows 32 bits.
  const double width_px = std::round((nx + 2) * square), height_px = std::round((ny + 2) * square);
  Require(width_px * height_px <= kMaxBoardPixels, "the board would be " + std::to_string(static_cast<long long>(width_px)) + " x " +
                                             std::to_string(static_cast<long long>(height_px)) +
                                             " pixels (at most 400 megapixels): give a lower --dpi");
  const int width = static_cast<int>(width_px), height = static_cast<int>(height_px);
  std::vector<std::vector<std::pair<int, double>>> xs(width), ys(height);
  for (int i = 0; i < width; ++i) xs[i] = Overlaps(i, margin, square, nx);
  for (int j = 0; j < height; ++j) ys[j] = Overlaps(j, margin, square, ny);
  cv::Mat image(height, width, CV_8UC1);
  for (int j = 0; j < height; ++j) {
    uint8_t* row = image.ptr<uint8_t>(j);
    for (int i = 0; i < width; ++i) {
      double black = 0;
      for (const auto& [a, fa] : xs[i])
        for (const auto& [b, fb] : ys[j])
          if ((a + b) % 2 == 0) black += fa * fb;
      row[i] = static_cast<uint8_t>(std::lround(255 * (1 - std::min(1.0, black))));
    }
  }
  return image;
}

std::string ChessboardSvg(const Pattern& pattern) {
  Require(pattern.kind == PatternKind::kChessboard, "only a chessboard pattern is drawn as a chessboard");
  RequirePrintableSquare(pattern);
  const double s = pattern.spacing * MillimetresPerUnit(pattern);
  const int nx = pattern.columns + 1, ny = pattern.rows + 1;
  const double width = (nx + 2) * s, height = (ny + 2) * s;
  char buf[320];
  std::snprintf(buf, sizeof(buf),
                "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" "
                "width=\"%.6gmm\" height=\"%.6gmm\" viewBox=\"0 0 %.6g %.6g\" shape-rendering=\"crispEdges\">\n",
                width, height, width, height);
  std::string svg = buf;
  svg += "<!-- " + pattern.ToString() + ": " + std::to_string(nx) + " x " + std::to_string(ny) +
         " squares, the drawing in mm; print at 100% (no fit to page) -->\n";
  std::snprintf(buf, sizeof(buf), "<rect x=\"0\" y=\"0\" width=\"%.6g\" height=\"%.6g\" fill=\"white\"/>\n<g fill=\"black\">\n",
                width, height);
  svg += buf;
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x)
      if ((x + y) % 2 == 0) {
        std::snprintf(buf, sizeof(buf), "<rect x=\"%.6g\" y=\"%.6g\" width=\"%.6g\" height=\"%.6g\"/>\n", (x + 1) * s,
                      (y + 1) * s, s, s);
        svg += buf;
      }
  svg += "</g>\n</svg>\n";
  return svg;
}

std::string PngWithDpi(const std::string& png, double dpi) {
  Require(dpi > 0 && std::isfinite(dpi), "a dpi must be positive");
  size_t ihdr_end = 0;
  std::vector<std::pair<size_t, size_t>> phys;  // (start, size) of pHYs chunks
  const bool ok = ForEachChunk(png, [&](const std::string& type, size_t at, uint32_t length) {
    if (type == "IHDR" && at == 8) ihdr_end = at + 12 + length;
    if (type == "pHYs") phys.emplace_back(at, 12 + length);
  });
  Require(ok && ihdr_end > 0, "not a PNG image (no IHDR chunk first)");
  std::string chunk;
  AppendBigEndian(9, &chunk);
  chunk += "pHYs";
  const uint32_t ppm = static_cast<uint32_t>(std::lround(dpi / 0.0254));
  AppendBigEndian(ppm, &chunk);
  AppendBigEndian(ppm, &chunk);
  chunk.push_back(1);  // unit: the metre
  const uint32_t crc = Crc32(reinterpret_cast<const unsigned char*>(chunk.data()) + 4, chunk.size() - 4) ^ 0xffffffffu;
  AppendBigEndian(crc, &chunk);
  std::string out = png.substr(0, ihdr_end) + chunk;
  size_t at = ihdr_end;
  for (const auto& [start, size] : phys) {
    out += png.substr(at, start - at);
    at = start + size;
  }
  return out + png.substr(at);
}

double PngDpi(const std::string& png) {
  double dpi = 0;
  ForEachChunk(png, [&](const std::string& type, size_t at, uint32_t length) {
    if (type == "pHYs" && length == 9 && png[at + 16] == 1) dpi = ReadBigEndian(png, at + 8) * 0.0254;
  });
  return dpi;
}

}  // namespace flexvi
