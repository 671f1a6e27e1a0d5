#include "flexvi/image/image_header.h"

#include <cctype>
#include <climits>
#include <cstdlib>
#include <cstring>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/text.h"

namespace flexvi {

namespace {

// Each reader follows the decoder OpenCV 4.6 picks for these bytes (by the signature its
// checkSignature tests) and reads the size that decoder would allocate, or fails where
// that decoder's header reader could read something else: a failure refuses the file,
// so the readers may be stricter than the decoders, never more lenient.

uint64_t Be(const std::string& b, size_t at, int n) {
  uint64_t v = 0;
  for (int k = 0; k < n; ++k) v = (v << 8) | static_cast<unsigned char>(b[at + k]);
  return v;
}

uint64_t Le(const std::string& b, size_t at, int n) {
  uint64_t v = 0;
  for (int k = n - 1; k >= 0; --k) v = (v << 8) | static_cast<unsigned char>(b[at + k]);
  return v;
}

bool Has(const std::string& b, size_t at, size_t n) { return at <= b.size() && n <= b.size() - at; }

bool Space(int c) { return std::isspace(static_cast<unsigned char>(c)) != 0; }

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
    // FF 00 is no marker: libjpeg skips it as stray bytes and goes on scanning, so a frame
    // header could hide in what a length jump here would pass over (a decoy before it).
    if (marker == 0x00) return false;
    const uint64_t length = Be(b, at + 2, 2);
    const bool frame = marker >= 0xc0 && marker <= 0xcf && marker != 0xc4 && marker != 0xc8 && marker != 0xcc;
    if (frame) {
      if (at + 9 > b.size()) return false;
      *h = static_cast<int64_t>(Be(b, at + 5, 2));
      *w = static_cast<int64_t>(Be(b, at + 7, 2));
      return true;
    }
    if (length < 2) return false;
    at += 2 + length;
  }
  return false;
}

// Classic TIFF and BigTIFF (libtiff): ImageWidth (256) and ImageLength (257) of the
// first directory, each exactly one unsigned value; a tag given twice counts its larger
// value.
bool Tiff(const std::string& b, int64_t* w, int64_t* h) {
  const bool little = b[0] == 'I';
  auto get = [&](uint64_t at, int n, uint64_t* v) {
    if (at > b.size() || static_cast<uint64_t>(n) > b.size() - at) return false;
    *v = little ? Le(b, at, n) : Be(b, at, n);
    return true;
  };
  uint64_t version = 0;
  if (!get(2, 2, &version)) return false;
  const bool big = version == 43;
  uint64_t ifd = 0, count = 0;
  if (big) {
    uint64_t offset_size = 0, zero = 1;
    if (!get(4, 2, &offset_size) || !get(6, 2, &zero) || offset_size != 8 || zero != 0 || !get(8, 8, &ifd)) return false;
  } else if (version != 42 || !get(4, 4, &ifd)) {
    return false;
  }
  if (!get(ifd, big ? 8 : 2, &count)) return false;
  const uint64_t entry_size = big ? 20 : 12;
  const uint64_t first = ifd + (big ? 8 : 2);
  if (count > (b.size() - first) / entry_size) return false;  // the directory is not all there
  *w = *h = -1;
  for (uint64_t k = 0; k < count; ++k) {
    const uint64_t e = first + entry_size * k;
    uint64_t tag = 0, type = 0, n = 0;
    get(e, 2, &tag);
    get(e + 2, 2, &type);
    if (tag != 256 && tag != 257) continue;
    get(e + 4, big ? 8 : 4, &n);
    const int bytes = type == 1 ? 1 : type == 3 ? 2 : type == 4 ? 4 : type == 16 ? 8 : 0;  // BYTE SHORT LONG LONG8
    if (n != 1 || bytes == 0 || (bytes == 8 && !big)) return false;
    uint64_t value = 0;
    get(e + (big ? 12 : 8), bytes, &value);
    const int64_t v = value > static_cast<uint64_t>(INT64_MAX / 2) ? INT64_MAX / 2 : static_cast<int64_t>(value);
    int64_t* side = tag == 256 ? w : h;
    if (v > *side) *side = v;
  }
  return *w >= 0 && *h >= 0;
}

// PBM, PGM, PPM (P1-P6): OpenCV's ReadNumber, which skips blanks and comments (from '#'
// to the end of the line, CR or LF) before each number.
bool Pnm(const std::string& b, int64_t* w, int64_t* h) {
  if (!Space(b[2])) return false;
  size_t at = 2;
  int64_t v[2];
  for (int k = 0; k < 2; ++k) {
    while (at < b.size() && !std::isdigit(static_cast<unsigned char>(b[at]))) {
      if (b[at] == '#') {
        while (at < b.size() && b[at] != '\n' && b[at] != '\r') ++at;
        ++at;
      } else if (Space(b[at])) {
        ++at;
      } else {
        return false;
      }
    }
    size_t digits = 0;
    v[k] = 0;
    while (at < b.size() && std::isdigit(static_cast<unsigned char>(b[at]))) {
      if (++digits > 12) return false;  // OpenCV refuses numbers over INT_MAX
      v[k] = v[k] * 10 + (b[at++] - '0');
    }
    if (digits == 0) return false;
  }
  *w = v[0];
  *h = v[1];
  return true;
}

// A number as OpenCV's PAM reader takes it (strtol with base 0: "0x10" is 16), refused
// unless it is a positive int.
bool PamNumber(const std::string& text, int64_t* v) {
  errno = 0;
  char* end = nullptr;
  const long value = std::strtol(text.c_str(), &end, 0);
  if (end == text.c_str() || errno != 0 || value < 1 || value > INT_MAX) return false;
  *v = value;
  return true;
}

// PAM (P7): OpenCV's ReadPAMHeaderLine, line by line up to ENDHDR; WIDTH and HEIGHT
// each once.
bool Pam(const std::string& b, int64_t* w, int64_t* h) {
  if (b[2] != '\n' && b[2] != '\r') return false;
  size_t at = 3;
  const auto line_end = [](char c) { return c == '\n' || c == '\r'; };
  *w = *h = -1;
  for (;;) {
    while (at < b.size() && Space(b[at])) ++at;
    if (at >= b.size()) return false;
    if (b[at] == '#') {
      while (at < b.size() && !line_end(b[at])) ++at;
      continue;
    }
    std::string ident;
    while (at < b.size() && !Space(b[at]) && ident.size() < 16) ident += b[at++];
    if (at >= b.size() || !Space(b[at])) return false;
    if (ident == "ENDHDR") break;
    if (ident != "WIDTH" && ident != "HEIGHT" && ident != "DEPTH" && ident != "MAXVAL" && ident != "TUPLTYPE")
      return false;
    std::string value;
    if (!line_end(b[at])) {
      while (at < b.size() && Space(b[at])) ++at;
      while (at < b.size() && !line_end(b[at]) && value.size() < 255) value += b[at++];
      if (at >= b.size() || !line_end(b[at])) return false;
    }
    ++at;
    if (ident == "WIDTH" || ident == "HEIGHT") {
      int64_t* side = ident == "WIDTH" ? w : h;
      int64_t v = 0;
      if (*side >= 0 || !PamNumber(value, &v)) return false;
      *side = v;
    }
  }
  return *w >= 0 && *h >= 0;
}

// PFM: "Pf\n" or "PF\n", then the width and the height, each up to the next blank
// (OpenCV's read_number, atoi).
bool Pfm(const std::string& b, int64_t* w, int64_t* h) {
  if (b[2] != '\n') return false;
  size_t at = 3;
  int64_t v[2];
  for (int k = 0; k < 2; ++k) {
    size_t digits = 0;
    v[k] = 0;
    while (at < b.size() && std::isdigit(static_cast<unsigned char>(b[at]))) {
      if (++digits > 10) return false;
      v[k] = v[k] * 10 + (b[at++] - '0');
    }
    // Anything but a blank after the digits, or nothing left, is not a header flexvi reads.
    if (digits == 0 || at >= b.size() || !Space(b[at]) || v[k] > INT_MAX) return false;
    ++at;
  }
  *w = v[0];
  *h = v[1];
  return true;
}

// WebP in its RIFF container (libwebp's WebPGetFeatures): the canvas of an extended file
// (VP8X), else the frame of a lossy (VP8) or lossless (VP8L) one.
bool WebP(const std::string& b, int64_t* w, int64_t* h) {
  if (!Has(b, 0, 30)) return false;
  const std::string chunk = b.substr(12, 4);
  if (chunk == "VP8X") {
    *w = static_cast<int64_t>(Le(b, 24, 3)) + 1;
    *h = static_cast<int64_t>(Le(b, 27, 3)) + 1;
    return true;
  }
  if (chunk == "VP8 ") {
    if (Be(b, 23, 3) != 0x9d012a) return false;
    *w = static_cast<int64_t>(Le(b, 26, 2) & 0x3fff);
    *h = static_cast<int64_t>(Le(b, 28, 2) & 0x3fff);
    return true;
  }
  if (chunk == "VP8L") {
    if (static_cast<unsigned char>(b[20]) != 0x2f) return false;
    const uint64_t bits = Le(b, 21, 4);
    *w = static_cast<int64_t>(bits & 0x3fff) + 1;
    *h = static_cast<int64_t>((bits >> 14) & 0x3fff) + 1;
    return true;
  }
  return false;
}

bool Bmp(const std::string& b, int64_t* w, int64_t* h) {
  if (!Has(b, 0, 26)) return false;
  const uint64_t header = Le(b, 14, 4);
  if (header == 12) {
    *w = static_cast<int64_t>(Le(b, 18, 2));
    *h = static_cast<int64_t>(Le(b, 20, 2));
    return true;
  }
  if (header < 36 || header > INT_MAX) return false;
  *w = static_cast<int32_t>(Le(b, 18, 4));
  *h = static_cast<int32_t>(Le(b, 22, 4));
  if (*w < 0) return false;
  *h = std::llabs(*h);  // negative: stored top-down
  return true;
}

}  // namespace

bool ImageSizeFromHeader(const std::string& b, int64_t* w, int64_t* h) {
  int64_t width = -1, height = -1;
  bool ok = false;
  if (b.size() >= 24 && b.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0) {
    ok = b.compare(12, 4, "IHDR") == 0;
    width = static_cast<int64_t>(Be(b, 16, 4));
    height = static_cast<int64_t>(Be(b, 20, 4));
  } else if (b.size() >= 4 && b.compare(0, 3, "\xff\xd8\xff") == 0) {
    ok = Jpeg(b, &width, &height);
  } else if (b.size() >= 2 && b[0] == 'B' && b[1] == 'M') {
    ok = Bmp(b, &width, &height);
  } else if (b.size() >= 8 && (b.compare(0, 2, "II") == 0 || b.compare(0, 2, "MM") == 0)) {
    ok = Tiff(b, &width, &height);
  } else if (b.size() >= 3 && b[0] == 'P' && b[1] >= '1' && b[1] <= '6') {
    ok = Pnm(b, &width, &height);
  } else if (b.size() >= 3 && b[0] == 'P' && b[1] == '7') {
    ok = Pam(b, &width, &height);
  } else if (b.size() >= 3 && b[0] == 'P' && (b[1] == 'f' || b[1] == 'F')) {
    ok = Pfm(b, &width, &height);
  } else if (b.size() >= 16 && b.compare(0, 4, "RIFF") == 0 && b.compare(8, 4, "WEBP") == 0) {
    ok = WebP(b, &width, &height);
  } else if (b.size() >= 12 && b.compare(0, 4, "\x59\xa6\x6a\x95") == 0) {
    ok = true;
    width = static_cast<int64_t>(Be(b, 4, 4));
    height = static_cast<int64_t>(Be(b, 8, 4));
  }
  if (!ok || width < 0 || height < 0) return false;
  *w = width;
  *h = height;
  return true;
}

std::string UnreadImageFormat(const std::string& b) {
  if (b.compare(0, 6, "#?RGBE") == 0 || b.compare(0, 10, "#?RADIANCE") == 0) return "Radiance HDR";
  if (b.compare(0, 4, "\x76\x2f\x31\x01") == 0) return "OpenEXR";
  if (b.compare(0, 12, std::string("\0\0\0\x0cjP  \r\n\x87\n", 12)) == 0 || b.compare(0, 4, "\xff\x4f\xff\x51") == 0)
    return "JPEG 2000";
  if (b.size() >= 132 && b.compare(128, 4, "DICM") == 0) return "DICOM";
  if (b.compare(0, 4, "NITF") == 0 || (b.size() >= 144 && b.compare(140, 4, "DTED") == 0)) return "NITF or DTED";
  return "";
}

void RequireImageSizeWithinLimit(const std::string& path, const std::string& bytes) {
  int64_t w = 0, h = 0;
  if (!ImageSizeFromHeader(bytes, &w, &h)) {
    const std::string format = UnreadImageFormat(bytes);
    Require(format.empty(), "image " + Quote(path) + " is " + (format[0] == 'O' ? "an " : "a ") + format +
                                " file: flexvi reads " + kReadableImageFormats + " images; convert it");
    // Not an image, or a header no decoder is given (it could state any size).
    throw Error("cannot decode image " + Quote(path) + " (corrupt or not an image): remove it from the set");
  }
  const double pixels = static_cast<double>(w) * static_cast<double>(h);  // sides up to 2^62
  Require(pixels <= static_cast<double>(kMaxImagePixels),
          "image " + Quote(path) + " is " + std::to_string(w) + " x " + std::to_string(h) + " pixels (" +
              std::to_string(static_cast<int64_t>(pixels / 1e6)) + " megapixels): flexvi decodes at most " +
              std::to_string(kMaxImagePixels / 1000000) + " megapixels; scale the image down");
  // A strip (100000 x 32) is no camera's view of a target; the detector's reduction to
  // its search size would leave it no rows (OpenCV's "(!dsize.empty())").
  Require(w < 1 || h < 1 || (w <= kMaxImageAspect * h && h <= kMaxImageAspect * w),
          "image " + Quote(path) + " is " + std::to_string(w) + " x " +
              std::to_string(h) + " pixels: one side more than " +
              std::to_string(kMaxImageAspect) +
              " times the other is not a camera image flexvi reads; crop or remove it");
}

void RequireImageHeaderFits(const std::string& path, const std::string& head, uint64_t size) {
  const bool tiff = head.size() >= 2 && (head.compare(0, 2, "II") == 0 || head.compare(0, 2, "MM") == 0);
  if (tiff) return;
  RequireImageSizeWithinLimit(path, head);  // an unreadable header: the decoder's message, now
  int64_t width = 0, height = 0;
  ImageSizeFromHeader(head, &width, &height);
  const double most = 16.0 * static_cast<double>(width) * static_cast<double>(height) + double(uint64_t{16} << 20);
  Require(static_cast<double>(size) <= most,
          Quote(path) + " holds " + FormatBytes(size) + ", far more than a " + std::to_string(width) + "x" +
              std::to_string(height) + " image needs: it is not an image file flexvi reads (padded or sparse)");
}

std::string ReadImageFile(const std::string& path) {
  // The header first: what it states bounds what the file may hold.
  return ReadFileHeadFirst(path, kImageFile, uint64_t{4} << 20, [&path](const std::string& head, uint64_t size) {
    RequireImageHeaderFits(path, head, size);
  });
}

namespace {
// core's duplicate check judges headers through this file (core cannot depend on image/).
const bool kHeadCheckRegistered = (SetImageHeadCheck(&RequireImageHeaderFits), true);
}  // namespace

}  // namespace flexvi
