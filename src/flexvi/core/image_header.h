// Image dimensions read from a file's header, before any decoding: a 20000 x 15059 image
// would otherwise be decoded (and searched for a target for minutes) before anything
// could refuse it.
#pragma once

#include <cstdint>
#include <string>

namespace flexvi {

// The largest image flexvi decodes, in pixels (width x height): 150 megapixels, above
// the largest machine-vision sensors (151 MP), far below OpenCV's own limit (2^30).
constexpr int64_t kMaxImagePixels = 150'000'000;

// Width and height stated by the header of a PNG, JPEG, BMP, TIFF or PNM (PGM, PPM) file
// held in `bytes`; false for other formats and for headers too short to tell.
bool ImageSizeFromHeader(const std::string& bytes, int64_t* width, int64_t* height);

// Throws flexvi::Error when the header of `bytes` (the file `path`) states an image of
// more than kMaxImagePixels pixels.
void RequireImageSizeWithinLimit(const std::string& path, const std::string& bytes);

}  // namespace flexvi
