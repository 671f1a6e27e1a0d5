// Reading and writing image files without loading OpenCV's image codecs at start-up.
//
// libopencv_imgcodecs and the ~140 libraries it needs (GDAL, gdcm, OpenEXR, libheif...)
// take 0.13 s to load and initialise, which every flexvi command paid before it did
// anything. Here JPEGs and PNGs, the common cases, are decoded with libjpeg and libpng
// directly, to the same pixels as cv::imdecode, with their libraries' messages caught (a
// corrupt file is one flexvi::Error, nothing on stderr); everything else (TIFF, BMP, PGM,
// ..., and all encoding) goes through OpenCV's imgcodecs, loaded with dlopen the first
// time it is needed. No flexvi library or program links libopencv_imgcodecs.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

namespace flexvi {

// Reads and decodes the image file `path` with cv::imread's `flags` (cv::IMREAD_*); the
// size its header states is checked against kMaxImagePixels (image_header.h) before
// decoding. Throws flexvi::Error for a file that cannot be read, decoded, or is too
// large; a JPEG or PNG that libjpeg or libpng finds corrupt (a warning for JPEG, as
// OpenCV would print it; an error for PNG) is refused with the library's reason in the
// message.
cv::Mat ReadImage(const std::string& path, int flags);
// The same for the bytes of a file already read (`path` names it in messages).
cv::Mat DecodeImage(const std::string& path, const std::string& bytes, int flags);

// Throws flexvi::Error naming `file` when its bytes are a JPEG without its end-of-image
// marker or a PNG without its IEND chunk (a truncated copy that decoders would fill
// with grey and only warn about).
void CheckImageComplete(const std::string& bytes, const std::string& file);

// cv::imdecode(bytes, flags), pixel for pixel: an empty Mat where cv::imdecode returns
// one, and cv::Exception where it throws. JPEGs and PNGs the own decoders decode (any
// flags but IMREAD_LOAD_GDAL and IMREAD_REDUCED_*, without corrupt data) are theirs;
// everything else is OpenCV's (loaded on first use), which prints what its libraries say.
cv::Mat DecodeImageBytes(const std::string& bytes, int flags);

// The direct JPEG decoder: true, with *out identical to cv::imdecode's (grey, BGR; CMYK
// converted as OpenCV converts it; the Exif orientation applied unless the flags say not
// to), when `bytes` is a JPEG that libjpeg decodes without an error, a warning or running
// out of data, read with flags other than IMREAD_LOAD_GDAL and IMREAD_REDUCED_*. False,
// *out untouched, for anything else (other flags, other formats, corrupt data). Never
// throws, prints nothing, thread-safe.
// `corrupt`, when given, receives libjpeg's warning when it declined for corrupt data.
bool DecodeJpegDirectly(const std::string& bytes, int flags, cv::Mat* out, std::string* corrupt = nullptr);

// cv::imencode(ext, image, *buf, params), through OpenCV's imgcodecs loaded on first use:
// the same bytes, the same return value and the same cv::Exception.
bool EncodeImage(const std::string& ext, const cv::Mat& image, std::vector<unsigned char>* buf,
                 const std::vector<int>& params = {});

// True once OpenCV's imgcodecs has been loaded by this module (for tests: reading JPEGs
// does not load it).
bool ImageCodecsLoaded();

// The file name OpenCV's imgcodecs is loaded by (its SONAME, from the build).
const char* ImageCodecsLibrary();

}  // namespace flexvi
