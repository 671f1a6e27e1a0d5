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

// The most one image side may exceed the other (a line-scan strip is refused).
constexpr int64_t kMaxImageAspect = 20;

// The formats whose headers flexvi reads (every other format is refused before decoding).
constexpr char kReadableImageFormats[] = "PNG, JPEG, TIFF, BMP, WebP, PNM (PBM, PGM, PPM), PAM, PFM or Sun raster";

// Width and height stated by the header of a PNG, JPEG, BMP, TIFF (BigTIFF too), PNM
// (P1-P6), PAM (P7), PFM, WebP or Sun raster file held in `bytes`, recognised by the
// signature OpenCV's decoders recognise it by; false for other formats and for headers
// that are malformed or too short to tell.
bool ImageSizeFromHeader(const std::string& bytes, int64_t* width, int64_t* height);

// The name of a format OpenCV 4.6 decodes but flexvi refuses (its size is not read from
// its header): "OpenEXR", "Radiance HDR", "JPEG 2000", "DICOM"; empty for any other bytes.
std::string UnreadImageFormat(const std::string& bytes);

// Throws flexvi::Error unless the header of `bytes` (the file `path`) states the size of
// an image of at most kMaxImagePixels pixels, neither side over kMaxImageAspect times the
// other: a file whose header cannot be read (another format, a corrupt or truncated
// header) is never handed to a decoder, since OpenCV's decoders allocate whatever their
// header says (up to 2^30 pixels).
void RequireImageSizeWithinLimit(const std::string& path, const std::string& bytes);

// ReadFile(path, kImageFile) (core/files.h) for an image: its header is read first, and a
// file larger than the image it states could be (16 bytes a pixel and 16 MiB) is refused
// before the rest is read; a header flexvi cannot read is refused as the decoder would
// refuse it.
std::string ReadImageFile(const std::string& path);

// Refuses an image whose header (`head`, the first bytes of a file of `size` bytes) flexvi
// cannot read, or which holds far more than the image it states could (16 bytes a pixel and
// 16 MiB of metadata): a sparse or padded file, before gigabytes are read. A TIFF may keep
// its directory at the end: not judged. ReadImageFile and core's duplicate check
// (SetImageHeadCheck, registered by this file) use it.
void RequireImageHeaderFits(const std::string& path, const std::string& head, uint64_t size);

}  // namespace flexvi
