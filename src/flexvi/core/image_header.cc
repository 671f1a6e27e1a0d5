#include "flexvi/core/image_header.h"

#include <cctype>
#include <cstdlib>

#include "flexvi/core/error.h"

namespace flexvi {

namespace {

uint32_t Be(const std::string& b, size_t at, int n) {
  uint32_t v = 0;
  for (int k = 0; k < n; ++k) v = (v << 8) | static_cast<unsigned char>(b[at + k]);
  return v;
}

uint32_t Le(const std::string& b, size_t at, int n) {
  uint32_t v = 0;
  for (int k = n - 1; k >= 0; --k) v = (v << 8) | static_cast<unsigned char>(b[at + k]);
  return v;
}

bool Jpeg(const std::string& b, int64_t* w, int64_t* h) {
  size_t at = 2;
  while (at + 4 <= b.size()) {
    if (static_cast<unsigned char>(b[at]) != 0xff) return false;
    const unsigned marker = static_cast<unsigned char>(b[at + 1]);
    if (marker == 0xff) {  // fill byte
      ++at;
      continue;
    }
    if (marker == 0xd8 || marker == 0x01 || (marker >= 0xd0 && marker <= 0xd7)) {
      at += 2;
      continue;
    }
    if (marker == 0xd9 || marker == 0xda) return false;  // end or scan data before a frame header
    const uint32_t length = Be(b, at + 2, 2);
    const bool frame = marker >= 0xc0 && marker <= 0xcf && marker != 0xc4 && marker != 0xc8 && marker != 0xcc;
    if (frame) {
      if (at + 9 > b.size()) return false;
      *h = Be(b, at + 5, 2);
      *w = Be(b, at + 7, 2);
      return true;
    }
    if (length < 2) return false;
    at += 2 + length;
  }
  return false;
}

bool Tiff(const std::string& b, int64_t* w, int64_t* h) {
  const bool little = b[0] == 'I';
  auto get = [&](size_t at, int n) -> int64_t {
    if (at + n > b.size()) return -1;
    return little ? Le(b, at, n) : Be(b, at, n);
  };
  const int64_t ifd = get(4, 4);
  const int64_t count = ifd < 0 ? -1 : get(ifd, 2);
  if (count < 0) return false;
  *w = *h = -1;
  for (int64_t k = 0; k < count; ++k) {
    const size_t e = ifd + 2 + 12 * k;
    const int64_t tag = get(e, 2), type = get(e + 2, 2);
    if (tag < 0 || type < 0) return false;
    const int64_t value = type == 3 ? get(e + 8, 2) : get(e + 8, 4);
    if (tag == 256) *w = value;
    if (tag == 257) *h = value;
  }
  return *w >= 0 && *h >= 0;
}

bool Pnm(const std::string& b, int64_t* w, int64_t* h) {
  size_t at = 2;
  int64_t v[2];
  for (int k = 0; k < 2; ++k) {
    while (at < b.size() && (std::isspace(static_cast<unsigned char>(b[at])) || b[at] == '#')) {
      if (b[at] == '#')
        while (at < b.size() && b[at] != '\n') ++at;
      else
        ++at;
    }
    size_t digits = 0;
    v[k] = 0;
    while (at < b.size() && std::isdigit(static_cast<unsigned char>(b[at])) && digits < 12) {
      v[k] = v[k] * 10 + (b[at++] - '0');
      ++digits;
    }
    if (digits == 0) return false;
  }
  *w = v[0];
  *h = v[1];
  return true;
}

}  // namespace

bool ImageSizeFromHeader(const std::string& b, int64_t* w, int64_t* h) {
  if (b.size() >= 24 && b.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0 && b.compare(12, 4, "IHDR") == 0) {
    *w = Be(b, 16, 4);
    *h = Be(b, 20, 4);
    return true;
  }
  if (b.size() >= 4 && static_cast<unsigned char>(b[0]) == 0xff && static_cast<unsigned char>(b[1]) == 0xd8)
    return Jpeg(b, w, h);
  if (b.size() >= 26 && b[0] == 'B' && b[1] == 'M') {
    *w = static_cast<int32_t>(Le(b, 18, 4));
    *h = static_cast<int32_t>(Le(b, 22, 4));
    *w = std::llabs(*w);
    *h = std::llabs(*h);  // negative: stored top-down
    return true;
  }
  if (b.size() >= 8 && (b.compare(0, 4, std::string("II*\0", 4)) == 0 || b.compare(0, 4, std::string("MM\0*", 4)) == 0))
    return Tiff(b, w, h);
  if (b.size() >= 3 && b[0] == 'P' && b[1] >= '1' && b[1] <= '6') return Pnm(b, w, h);
  return false;
}

void RequireImageSizeWithinLimit(const std::string& path, const std::string& bytes) {
  int64_t w = 0, h = 0;
  if (!ImageSizeFromHeader(bytes, &w, &h)) return;  // the decoder has its own limit (2^30 pixels)
  const double pixels = static_cast<double>(w) * static_cast<double>(h);  // sides up to 2^32
  Require(pixels <= static_cast<double>(kMaxImagePixels),
          "image '" + path + "' is " + std::to_string(w) + " x " + std::to_string(h) + " pixels (" +
              std::to_string(static_cast<int64_t>(pixels / 1e6)) + " megapixels): flexvi decodes at most " +
              std::to_string(kMaxImagePixels / 1000000) + " megapixels; scale the image down");
}

}  // namespace flexvi
