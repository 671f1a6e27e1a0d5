// The image codec against OpenCV on the same input: the JPEGs and PNGs decoded directly
// are pixel for pixel cv::imdecode's; everything else is cv::imdecode's and
// cv::imencode's answer.
#include "flexvi/image/image_codec.h"

#include <dlfcn.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <random>
#include <string>
#include <tuple>
#include <vector>

extern "C" {
#include <jpeglib.h>
}
#include <png.h>
#include <zlib.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/testing/error_of.h"

namespace flexvi {
namespace {

namespace fs = std::filesystem;

std::string Encode(const std::string& ext, const cv::Mat& image, const std::vector<int>& params = {}) {
  std::vector<uchar> buf;
  EXPECT_TRUE(cv::imencode(ext, image, buf, params)) << ext;
  return std::string(buf.begin(), buf.end());
}

cv::Mat OpenCvDecode(const std::string& bytes, int flags) {
  return cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data())), flags);
}

// A picture with smooth shading, sharp edges, saturated colours and noise, so that every
// stage of the decoder (entropy decoding, IDCT, chroma upsampling, colour conversion,
// clamping) has work to do.
cv::Mat TestPicture(int rows, int cols, int channels, unsigned seed) {
  cv::Mat image(rows, cols, CV_8UC3);
  std::mt19937 random(seed);
  std::uniform_int_distribution<int> noise(-40, 40);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const bool square = ((r / 7) + (c / 5)) % 2 == 0;
      cv::Vec3b& p = image.at<cv::Vec3b>(r, c);
      p[0] = cv::saturate_cast<uchar>((square ? 255 : 0) + noise(random));
      p[1] = cv::saturate_cast<uchar>(255.0 * r / std::max(1, rows - 1) + noise(random));
      p[2] = cv::saturate_cast<uchar>(255.0 * c / std::max(1, cols - 1) + noise(random));
    }
  if (channels == 1) cv::cvtColor(image, image, cv::COLOR_BGR2GRAY);
  return image;
}

// JPEG through libjpeg directly, for what cv::imencode cannot write: chroma sampling
// other than 4:2:0 and 4:4:4, and CMYK (stored as YCCK with an Adobe segment, as
// Photoshop writes it, with `ycck`).
std::string EncodeWithLibjpeg(const cv::Mat& image, int h_samp, int v_samp, bool cmyk = false,
                              bool ycck = false) {
  jpeg_compress_struct cinfo;
  jpeg_error_mgr error;
  cinfo.err = jpeg_std_error(&error);
  jpeg_create_compress(&cinfo);
  unsigned char* out = nullptr;
  unsigned long size = 0;
  jpeg_mem_dest(&cinfo, &out, &size);
  cinfo.image_width = image.cols;
  cinfo.image_height = image.rows;
  cinfo.input_components = cmyk ? 4 : image.channels();
  cinfo.in_color_space = cmyk ? JCS_CMYK : image.channels() == 3 ? JCS_EXT_BGR : JCS_GRAYSCALE;
  jpeg_set_defaults(&cinfo);
  jpeg_set_quality(&cinfo, 90, TRUE);
  if (cmyk && ycck) jpeg_set_colorspace(&cinfo, JCS_YCCK);
  if (!cmyk && image.channels() == 3) {
    cinfo.comp_info[0].h_samp_factor = h_samp;
    cinfo.comp_info[0].v_samp_factor = v_samp;
  }
  jpeg_start_compress(&cinfo, TRUE);
  cv::Mat rows = image;
  if (cmyk) {  // C, M, Y from the picture, K from its brightness
    cv::Mat grey;
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
    std::vector<cv::Mat> planes;
    cv::split(image, planes);
    planes.push_back(grey);
    cv::merge(planes, rows);
  }
  while (cinfo.next_scanline < cinfo.image_height) {
    JSAMPROW row = rows.ptr<uchar>(static_cast<int>(cinfo.next_scanline));
    jpeg_write_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_compress(&cinfo);
  jpeg_destroy_compress(&cinfo);
  std::string bytes(reinterpret_cast<char*>(out), size);
  std::free(out);
  return bytes;
}

// The sampling factors of a JPEG's first component and its component count, as libjpeg
// reads them: what a test claims to encode is what it encoded.
struct JpegLayout {
  int components = 0, h_samp = 0, v_samp = 0;
  bool progressive = false;
  unsigned restart_interval = 0;
};
JpegLayout LayoutOf(const std::string& bytes) {
  jpeg_decompress_struct cinfo;
  jpeg_error_mgr error;
  cinfo.err = jpeg_std_error(&error);
  jpeg_create_decompress(&cinfo);
  jpeg_mem_src(&cinfo, reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size());
  jpeg_read_header(&cinfo, TRUE);
  JpegLayout layout{cinfo.num_components, cinfo.comp_info[0].h_samp_factor, cinfo.comp_info[0].v_samp_factor,
                    cinfo.progressive_mode != 0, cinfo.restart_interval};
  jpeg_destroy_decompress(&cinfo);
  return layout;
}

// The warnings libjpeg gives decoding `bytes` whole (silenced), -1 for an error: the
// corrupt test inputs are corrupt.
struct CountingErrors {
  jpeg_error_mgr pub;
  std::jmp_buf jump;
};
int LibjpegWarnings(const std::string& bytes) {
  jpeg_decompress_struct cinfo;
  CountingErrors error;
  cinfo.err = jpeg_std_error(&error.pub);
  error.pub.error_exit = [](j_common_ptr c) { std::longjmp(reinterpret_cast<CountingErrors*>(c->err)->jump, 1); };
  error.pub.output_message = [](j_common_ptr) {};
  if (setjmp(error.jump) != 0) {
    jpeg_destroy_decompress(&cinfo);
    return -1;
  }
  jpeg_create_decompress(&cinfo);
  jpeg_mem_src(&cinfo, reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size());
  jpeg_read_header(&cinfo, TRUE);
  jpeg_start_decompress(&cinfo);
  std::vector<unsigned char> row(cinfo.output_width * cinfo.output_components);
  while (cinfo.output_scanline < cinfo.output_height) {
    JSAMPROW p = row.data();
    jpeg_read_scanlines(&cinfo, &p, 1);
  }
  jpeg_finish_decompress(&cinfo);
  const int warnings = static_cast<int>(error.pub.num_warnings);
  jpeg_destroy_decompress(&cinfo);
  return warnings;
}

// The same Mat: size, type and every byte.
::testing::AssertionResult Identical(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type())
    return ::testing::AssertionFailure() << a.cols << "x" << a.rows << " type " << a.type() << " against " << b.cols
                                         << "x" << b.rows << " type " << b.type();
  for (int r = 0; r < a.rows; ++r)
    if (std::memcmp(a.ptr(r), b.ptr(r), a.cols * a.elemSize()) != 0)
      return ::testing::AssertionFailure() << "pixels differ in row " << r << " (max difference "
                                           << cv::norm(a, b, cv::NORM_INF) << ")";
  return ::testing::AssertionSuccess();
}

// The flags flexvi reads with (grey, colour, unchanged) and the others its decoders take.
const std::vector<int> kOwnFlags = {cv::IMREAD_GRAYSCALE,
                                    cv::IMREAD_COLOR,
                                    cv::IMREAD_UNCHANGED,
                                    cv::IMREAD_ANYCOLOR,
                                    cv::IMREAD_ANYDEPTH,
                                    cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR,
                                    cv::IMREAD_GRAYSCALE | cv::IMREAD_IGNORE_ORIENTATION,
                                    cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION};

bool IsJpeg(const std::string& bytes) { return bytes.compare(0, 2, "\xFF\xD8") == 0; }

// Decoded directly (without OpenCV's imgcodecs), to cv::imdecode's pixels, for every flag
// set the own decoders take.
void ExpectDirectAndIdentical(const std::string& bytes, const std::string& what,
                              const std::vector<int>& flag_sets = kOwnFlags) {
  for (int flags : flag_sets) {
    const cv::Mat reference = OpenCvDecode(bytes, flags);
    ASSERT_FALSE(reference.empty()) << what;
    if (IsJpeg(bytes)) {
      cv::Mat ours;
      EXPECT_TRUE(DecodeJpegDirectly(bytes, flags, &ours)) << what << " flags " << flags;
      EXPECT_TRUE(Identical(ours, reference)) << what << " flags " << flags;
    }
    EXPECT_TRUE(Identical(DecodeImageBytes(bytes, flags), reference))
        << what << " flags " << flags;
    EXPECT_TRUE(Identical(DecodeImage(IsJpeg(bytes) ? "a.jpg" : "a.png", bytes, flags),
                          reference))
        << what << " flags " << flags;
  }
}

// Left to OpenCV: DecodeJpegDirectly declines and leaves *out alone, and DecodeImageBytes
// is cv::imdecode.
void ExpectOpenCvDecodes(const std::string& bytes, int flags, const std::string& what) {
  cv::Mat untouched(2, 3, CV_8UC1, cv::Scalar(7));
  cv::Mat out = untouched;
  EXPECT_FALSE(DecodeJpegDirectly(bytes, flags, &out)) << what;
  EXPECT_EQ(out.data, untouched.data) << what;
  const cv::Mat reference = OpenCvDecode(bytes, flags);
  const cv::Mat ours = DecodeImageBytes(bytes, flags);
  EXPECT_EQ(ours.empty(), reference.empty()) << what;
  if (!reference.empty()) EXPECT_TRUE(Identical(ours, reference)) << what;
}

using testing::ErrorOf;

TEST(ImageCodecTest, SyntheticJpegsAsOpenCvDecodesThem) {
  for (int channels : {1, 3})
    for (const cv::Size size : {cv::Size(1, 1), cv::Size(17, 9), cv::Size(9, 17), cv::Size(640, 480)}) {
      const cv::Mat picture = TestPicture(size.height, size.width, channels, 5);
      const std::string what = std::to_string(channels) + " channel(s) " + std::to_string(size.width) + "x" +
                               std::to_string(size.height);
      const std::string baseline = Encode(".jpg", picture);
      EXPECT_EQ(LayoutOf(baseline).components, channels);
      if (channels == 3) {
        EXPECT_EQ(LayoutOf(baseline).h_samp, 2) << "cv::imencode writes 4:2:0";
        EXPECT_EQ(LayoutOf(baseline).v_samp, 2);
      }
      ExpectDirectAndIdentical(baseline, what + " 4:2:0, quality 95");
      // OpenCV 4.6 has no IMWRITE_JPEG_SAMPLING_FACTOR (and its luma and chroma
      // qualities keep 4:2:0): 4:4:4 from libjpeg.
      const std::string full = EncodeWithLibjpeg(picture, 1, 1);
      EXPECT_EQ(LayoutOf(full).h_samp * LayoutOf(full).v_samp, 1) << "4:4:4";
      ExpectDirectAndIdentical(full, what + " 4:4:4");
      const std::string progressive = Encode(".jpg", picture, {cv::IMWRITE_JPEG_PROGRESSIVE, 1});
      EXPECT_TRUE(LayoutOf(progressive).progressive);
      ExpectDirectAndIdentical(progressive, what + " progressive");
      const std::string restarts = Encode(".jpg", picture, {cv::IMWRITE_JPEG_RST_INTERVAL, 3});
      EXPECT_EQ(LayoutOf(restarts).restart_interval, 3u);
      ExpectDirectAndIdentical(restarts, what + " restart interval 3");
      ExpectDirectAndIdentical(Encode(".jpg", picture, {cv::IMWRITE_JPEG_OPTIMIZE, 1, cv::IMWRITE_JPEG_QUALITY, 30}),
                               what + " optimised Huffman tables, quality 30");
      ExpectDirectAndIdentical(Encode(".jpg", picture, {cv::IMWRITE_JPEG_QUALITY, 100}), what + " quality 100");
    }
}

TEST(ImageCodecTest, OtherChromaSamplingsAsOpenCvDecodesThem) {
  const cv::Mat picture = TestPicture(37, 29, 3, 9);
  for (const auto& [h, v] : std::vector<std::pair<int, int>>{{2, 1}, {1, 2}, {4, 1}, {1, 1}, {2, 2}}) {
    const std::string bytes = EncodeWithLibjpeg(picture, h, v);
    ASSERT_EQ(LayoutOf(bytes).h_samp, h);
    ASSERT_EQ(LayoutOf(bytes).v_samp, v);
    ExpectDirectAndIdentical(bytes, "sampling " + std::to_string(h) + "x" + std::to_string(v));
  }
}

// A TIFF structure as Exif holds it: byte order `order` ("II" or "MM"), IFD0 at `ifd`
// (padding before it), its entries (tag, type, count, value or offset) and the bytes
// after.
struct ExifEntry {
  uint16_t tag, type;
  uint32_t count, value;
};
std::string ExifTiff(const std::string& order, uint32_t ifd,
                     const std::vector<ExifEntry>& entries,
                     const std::string& tail = "") {
  const bool intel = order == "II";
  const auto u16 = [&](uint32_t v) {
    return intel ? std::string{static_cast<char>(v & 0xFF), static_cast<char>(v >> 8)}
                 : std::string{static_cast<char>(v >> 8), static_cast<char>(v & 0xFF)};
  };
  const auto u32 = [&](uint32_t v) {
    return intel ? u16(v & 0xFFFF) + u16(v >> 16) : u16(v >> 16) + u16(v & 0xFFFF);
  };
  std::string tiff = order + u16(0x2A) + u32(ifd);
  tiff.resize(ifd, '\0');
  tiff += u16(static_cast<uint32_t>(entries.size()));
  for (const ExifEntry& e : entries)
    tiff += u16(e.tag) + u16(e.type) + u32(e.count) +
            (e.type == 3 && e.count == 1 ? u16(e.value) + u16(0) : u32(e.value));
  return tiff + u32(0) + tail;
}

std::string OrientationTiff(int orientation, const std::string& order = "II") {
  return ExifTiff(order, 8, {{0x0112, 3, 1, static_cast<uint32_t>(orientation)}});
}

// An APP1 segment holding `tiff` as Exif, inserted after the start-of-image marker.
std::string WithExif(const std::string& jpeg, const std::string& tiff) {
  const std::string payload = std::string("Exif\0\0", 6) + tiff;
  const size_t length = payload.size() + 2;
  const std::string segment = std::string("\xFF\xE1", 2) + static_cast<char>(length >> 8) +
                              static_cast<char>(length & 0xFF) + payload;
  return jpeg.substr(0, 2) + segment + jpeg.substr(2);
}

std::string WithExifOrientation(const std::string& jpeg, int orientation) {
  return WithExif(jpeg, OrientationTiff(orientation));
}

TEST(ImageCodecTest, ExifOrientationIsOpenCvs) {
  const cv::Mat picture = TestPicture(24, 40, 3, 3);
  const std::string jpeg = Encode(".jpg", picture);
  const std::string rotated = WithExifOrientation(jpeg, 6);
  ASSERT_EQ(OpenCvDecode(rotated, cv::IMREAD_COLOR).rows, 40)
      << "OpenCV applies the orientation";
  ASSERT_EQ(OpenCvDecode(rotated, cv::IMREAD_UNCHANGED).rows, 24)
      << "but not for IMREAD_UNCHANGED";
  for (int orientation = 0; orientation <= 9; ++orientation) {
    ExpectDirectAndIdentical(WithExifOrientation(jpeg, orientation),
                             "Exif orientation " + std::to_string(orientation));
    ExpectDirectAndIdentical(
        WithExif(jpeg, OrientationTiff(orientation, "MM")),
        "big-endian Exif orientation " + std::to_string(orientation));
  }
  // OpenCV's reader's corners: IFD0 elsewhere than at 8, an entry before the orientation
  // that points outside the data (reading stops there), the first of two orientations, a
  // byte order of neither kind, a segment too short, an APP1 without Exif.
  const std::vector<std::pair<std::string, std::string>> tiffs = {
      {"IFD0 at 20", ExifTiff("II", 20, {{0x0112, 3, 1, 6}})},
      {"IFD0 at 20, big-endian", ExifTiff("MM", 20, {{0x0112, 3, 1, 8}})},
      {"a string before",
       ExifTiff("II", 8, {{0x010F, 2, 4, 0x41424300}, {0x0112, 3, 1, 6}})},
      {"a string outside before",
       ExifTiff("II", 8, {{0x010F, 2, 40, 5000}, {0x0112, 3, 1, 6}})},
      {"a string outside after",
       ExifTiff("II", 8, {{0x0112, 3, 1, 6}, {0x010F, 2, 40, 5000}})},
      {"a rational outside before",
       ExifTiff("II", 8, {{0x011A, 5, 1, 0xFFFFFFF0u}, {0x0112, 3, 1, 5}})},
      {"a rational inside before",
       ExifTiff("II", 8, {{0x011A, 5, 1, 8}, {0x0112, 3, 1, 5}})},
      {"primaries wrapping around",
       ExifTiff("II", 8, {{0x013F, 5, 6, 0xFFFFFFF8u}, {0x0112, 3, 1, 7}})},
      {"white point at the end",
       ExifTiff("MM", 8, {{0x013E, 5, 2, 30}, {0x0112, 3, 1, 3}})},
      {"two orientations", ExifTiff("II", 8, {{0x0112, 3, 1, 6}, {0x0112, 3, 1, 3}})},
      {"an unknown tag, then orientation",
       ExifTiff("II", 8, {{0x9999, 3, 1, 1}, {0x0112, 3, 1, 2}})},
      {"more entries than data",
       ExifTiff("II", 8, {{0x0112, 3, 1, 4}}).substr(0, 22) + std::string("\x30\0", 2)},
      {"order IM", "IM" + OrientationTiff(6).substr(2)},
      {"order XX", "XX" + OrientationTiff(6).substr(2)},
      {"short", "II*"},
      {"empty", ""},
  };
  for (const auto& [what, tiff] : tiffs)
    ExpectDirectAndIdentical(WithExif(jpeg, tiff), "Exif " + what);
  std::string xmp = "http://ns.adobe.com/xap/1.0/";
  xmp += std::string(1, '\0') + "<x:xmpmeta/>";
  ExpectDirectAndIdentical(WithExif(jpeg, xmp), "XMP in APP1");
  // Only the first APP1 counts.
  ExpectDirectAndIdentical(WithExif(WithExifOrientation(jpeg, 6), xmp), "XMP, then Exif");
  ExpectDirectAndIdentical(WithExif(WithExifOrientation(jpeg, 6), OrientationTiff(3)),
                           "Exif 3, then Exif 6");
}

TEST(ImageCodecTest, CmykAndYcckJpegsAsOpenCvDecodesThem) {
  const std::string cmyk = EncodeWithLibjpeg(TestPicture(21, 33, 3, 4), 1, 1, true);
  ASSERT_EQ(LayoutOf(cmyk).components, 4);
  ExpectDirectAndIdentical(cmyk, "CMYK");
  ExpectDirectAndIdentical(WithExifOrientation(cmyk, 8), "CMYK, Exif orientation 8");
  // Adobe's YCCK (an APP14 segment says so), as Photoshop writes CMYK.
  const std::string ycck = EncodeWithLibjpeg(TestPicture(19, 26, 3, 12), 1, 1, true, true);
  ASSERT_NE(ycck.find("Adobe"), std::string::npos) << "an APP14 segment";
  ExpectDirectAndIdentical(ycck, "Adobe YCCK");
}

// A JPEG without its Huffman tables (Motion JPEG frames leave out the standard ones).
TEST(ImageCodecTest, JpegWithoutHuffmanTablesAsOpenCvDecodesIt) {
  const std::string jpeg = Encode(".jpg", TestPicture(30, 44, 3, 13));
  std::string stripped = jpeg.substr(0, 2);
  size_t at = 2, tables = 0;
  while (at + 4 <= jpeg.size() && static_cast<unsigned char>(jpeg[at + 1]) != 0xDA) {
    const size_t length = (static_cast<unsigned char>(jpeg[at + 2]) << 8) |
                          static_cast<unsigned char>(jpeg[at + 3]);
    if (static_cast<unsigned char>(jpeg[at + 1]) == 0xC4)
      ++tables;
    else
      stripped += jpeg.substr(at, length + 2);
    at += length + 2;
  }
  stripped += jpeg.substr(at);
  ASSERT_GT(tables, 0u);
  ASSERT_EQ(stripped.find("\xFF\xC4"), std::string::npos);
  ExpectDirectAndIdentical(stripped, "no Huffman tables");
}

TEST(ImageCodecTest, OtherFlagsAndFormatsAreOpenCvs) {
  const cv::Mat colour = TestPicture(33, 48, 3, 6);
  const std::string jpeg = Encode(".jpg", colour), png = Encode(".png", colour);
  for (int flags : kOwnFlags) {
    ExpectDirectAndIdentical(jpeg, "JPEG with flags " + std::to_string(flags));
    ExpectDirectAndIdentical(png, "PNG with flags " + std::to_string(flags));
  }
  for (int flags : std::vector<int>{cv::IMREAD_REDUCED_GRAYSCALE_2,
                                    cv::IMREAD_REDUCED_COLOR_4, cv::IMREAD_LOAD_GDAL}) {
    if (flags != cv::IMREAD_LOAD_GDAL)
      ASSERT_FALSE(OpenCvDecode(jpeg, flags).empty()) << flags;
    ExpectOpenCvDecodes(jpeg, flags, "JPEG with flags " + std::to_string(flags));
  }
  for (const char* ext : {".bmp", ".tif", ".pgm", ".ppm"}) {
    const cv::Mat image = std::string(ext) == ".pgm" ? TestPicture(19, 23, 1, 2) : colour;
    for (int flags : {cv::IMREAD_GRAYSCALE, cv::IMREAD_COLOR, cv::IMREAD_UNCHANGED})
      ExpectOpenCvDecodes(Encode(ext, image), flags, std::string(ext) + " flags " + std::to_string(flags));
  }
  EXPECT_TRUE(ImageCodecsLoaded());
}

// ---------------------------------------------------------------------------------------
// PNG

// A PNG written by libpng: `rows` holds height rows of width samples of `bit_depth` bits
// (packed for depths below 8, big-endian for 16), as png_write_row takes them.
struct PngSpec {
  int width = 0, height = 0, bit_depth = 8, colour_type = PNG_COLOR_TYPE_GRAY;
  bool interlaced = false;
  std::vector<png_color> palette;
  std::vector<png_byte> trans_alpha;  // palette transparency
  bool trans_colour = false;          // a transparent grey or RGB value
  std::string exif;                   // an eXIf chunk
};
std::string EncodeWithLibpng(const PngSpec& spec,
                             const std::vector<std::vector<png_byte>>& rows) {
  png_structp png =
      png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  std::string bytes;
  png_set_write_fn(
      png, &bytes,
      [](png_structp p, png_bytep data, size_t n) {
        static_cast<std::string*>(png_get_io_ptr(p))
            ->append(reinterpret_cast<char*>(data), n);
      },
      [](png_structp) {});
  png_set_IHDR(png, info, spec.width, spec.height, spec.bit_depth, spec.colour_type,
               spec.interlaced ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  if (!spec.palette.empty())
    png_set_PLTE(png, info, spec.palette.data(), static_cast<int>(spec.palette.size()));
  png_color_16 trans{};
  trans.gray = 3;
  trans.red = 200, trans.green = 10, trans.blue = 7;
  if (!spec.trans_alpha.empty() || spec.trans_colour)
    png_set_tRNS(png, info, spec.trans_alpha.empty() ? nullptr : spec.trans_alpha.data(),
                 static_cast<int>(spec.trans_alpha.size()),
                 spec.trans_colour ? &trans : nullptr);
  if (!spec.exif.empty())
    png_set_eXIf_1(png, info, static_cast<png_uint_32>(spec.exif.size()),
                   reinterpret_cast<png_bytep>(const_cast<char*>(spec.exif.data())));
  png_write_info(png, info);
  const int passes = png_set_interlace_handling(png);
  for (int pass = 0; pass < passes; ++pass)
    for (const auto& row : rows) png_write_row(png, row.data());
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return bytes;
}

// Random samples for a PNG of the spec's layout.
std::vector<std::vector<png_byte>> RandomRows(const PngSpec& spec, unsigned seed) {
  const int channels = spec.colour_type == PNG_COLOR_TYPE_RGB          ? 3
                       : spec.colour_type == PNG_COLOR_TYPE_RGB_ALPHA  ? 4
                       : spec.colour_type == PNG_COLOR_TYPE_GRAY_ALPHA ? 2
                                                                       : 1;
  const size_t bytes =
      (static_cast<size_t>(spec.width) * channels * spec.bit_depth + 7) / 8;
  std::mt19937 random(seed);
  std::vector<std::vector<png_byte>> rows(spec.height, std::vector<png_byte>(bytes));
  const unsigned palette =
      static_cast<unsigned>(std::max<size_t>(1, spec.palette.size()));
  for (auto& row : rows)
    for (png_byte& b : row) {
      b = static_cast<png_byte>(random());
      if (spec.colour_type == PNG_COLOR_TYPE_PALETTE && spec.bit_depth == 8)
        b = static_cast<png_byte>(b % palette);
    }
  if (spec.colour_type == PNG_COLOR_TYPE_PALETTE &&
      spec.bit_depth < 8) {  // indices within the palette
    const int per_byte = 8 / spec.bit_depth, mask = (1 << spec.bit_depth) - 1;
    for (auto& row : rows)
      for (png_byte& b : row) {
        int packed = 0;
        for (int k = 0; k < per_byte; ++k)
          packed = (packed << spec.bit_depth) | ((random() & mask) % palette);
        b = static_cast<png_byte>(packed);
      }
  }
  return rows;
}

std::vector<png_color> RandomPalette(int entries, unsigned seed) {
  std::mt19937 random(seed);
  std::vector<png_color> palette(entries);
  for (png_color& c : palette)
    c = {static_cast<png_byte>(random()), static_cast<png_byte>(random()),
         static_cast<png_byte>(random())};
  return palette;
}

TEST(ImageCodecTest, PngsOfEveryKindAsOpenCvDecodesThem) {
  std::vector<std::pair<std::string, PngSpec>> specs;
  for (int depth : {1, 2, 4, 8, 16})
    specs.push_back({"grey " + std::to_string(depth) + " bit", {29, 17, depth}});
  for (int depth : {8, 16}) {
    const std::string bits = " " + std::to_string(depth) + " bit";
    specs.push_back({"grey+alpha" + bits, {23, 19, depth, PNG_COLOR_TYPE_GRAY_ALPHA}});
    specs.push_back({"RGB" + bits, {31, 13, depth, PNG_COLOR_TYPE_RGB}});
    specs.push_back({"RGBA" + bits, {17, 21, depth, PNG_COLOR_TYPE_RGB_ALPHA}});
    PngSpec transparent_rgb{18, 11, depth, PNG_COLOR_TYPE_RGB};
    transparent_rgb.trans_colour = true;
    specs.push_back({"RGB with a transparent colour" + bits, transparent_rgb});
    PngSpec transparent_grey{18, 11, depth, PNG_COLOR_TYPE_GRAY};
    transparent_grey.trans_colour = true;
    specs.push_back({"grey with a transparent value" + bits, transparent_grey});
    PngSpec interlaced{37, 26, depth, PNG_COLOR_TYPE_RGB};
    interlaced.interlaced = true;
    specs.push_back({"interlaced RGB" + bits, interlaced});
  }
  for (int depth : {1, 2, 4, 8}) {
    PngSpec palette{27, 15, depth, PNG_COLOR_TYPE_PALETTE};
    palette.palette = RandomPalette(1 << std::min(depth, 5), 40u + depth);
    specs.push_back({"palette " + std::to_string(depth) + " bit", palette});
    palette.trans_alpha = {0, 128, 255};
    palette.trans_alpha.resize(std::min<size_t>(3, palette.palette.size()));
    specs.push_back(
        {"palette with transparency " + std::to_string(depth) + " bit", palette});
  }
  PngSpec interlaced_grey{40, 33, 4, PNG_COLOR_TYPE_GRAY};
  interlaced_grey.interlaced = true;
  specs.push_back({"interlaced grey 4 bit", interlaced_grey});
  unsigned seed = 100;
  for (const auto& [what, spec] : specs) {
    const std::string png = EncodeWithLibpng(spec, RandomRows(spec, ++seed));
    ASSERT_EQ(png.compare(0, 4, "\x89PNG"), 0) << what;
    ExpectDirectAndIdentical(png, what);
  }
  // What cv::imencode writes: 8- and 16-bit, 1, 3 and 4 channels.
  for (int type : {CV_8UC1, CV_8UC3, CV_8UC4, CV_16UC1, CV_16UC3, CV_16UC4}) {
    cv::Mat image(21, 34, type);
    cv::randu(image, 0, CV_MAT_DEPTH(type) == CV_16U ? 65536 : 256);
    ExpectDirectAndIdentical(Encode(".png", image),
                             "cv::imencode type " + std::to_string(type));
  }
  EXPECT_EQ(
      DecodeImage("g.png", Encode(".png", cv::Mat(5, 6, CV_16UC1, cv::Scalar(40000))),
                  cv::IMREAD_UNCHANGED)
          .at<uint16_t>(2, 3),
      40000)
      << "16-bit samples in the machine's order";
}

TEST(ImageCodecTest, PngExifOrientationIsOpenCvs) {
  PngSpec spec{24, 40, 8, PNG_COLOR_TYPE_RGB};
  const auto rows = RandomRows(spec, 77);
  for (int orientation = 1; orientation <= 8; ++orientation) {
    spec.exif = OrientationTiff(orientation, orientation % 2 ? "II" : "MM");
    const std::string png = EncodeWithLibpng(spec, rows);
    ASSERT_NE(png.find("eXIf"), std::string::npos);
    ExpectDirectAndIdentical(png, "PNG Exif orientation " + std::to_string(orientation));
  }
  spec.exif = OrientationTiff(6);
  EXPECT_EQ(OpenCvDecode(EncodeWithLibpng(spec, rows), cv::IMREAD_COLOR).rows, 24)
      << "OpenCV rotates PNGs too";
}

// The chunk of `type` (its length field) in a PNG; the data is at +8, the CRC after it.
size_t ChunkAt(const std::string& png, const std::string& type) {
  const size_t at = png.find(type);
  EXPECT_NE(at, std::string::npos) << type;
  return at - 4;
}
uint32_t ChunkLength(const std::string& png, size_t chunk) {
  const auto b = [&](size_t i) {
    return static_cast<uint32_t>(static_cast<unsigned char>(png[chunk + i]));
  };
  return (b(0) << 24) | (b(1) << 16) | (b(2) << 8) | b(3);
}
std::string BigEndian32(uint32_t v) {
  return {static_cast<char>(v >> 24), static_cast<char>(v >> 16),
          static_cast<char>(v >> 8), static_cast<char>(v)};
}
// A chunk with its length and CRC.
std::string Chunk(const std::string& type, const std::string& data) {
  const std::string body = type + data;
  return BigEndian32(static_cast<uint32_t>(data.size())) + body +
         BigEndian32(static_cast<uint32_t>(
             crc32(0, reinterpret_cast<const Bytef*>(body.data()), body.size())));
}

// What reaches stderr while `f` runs.
std::string StderrOf(const std::function<void()>& f) {
  ::testing::internal::CaptureStderr();
  f();
  return ::testing::internal::GetCapturedStderr();
}

// A PNG whose data libpng refuses: one flexvi::Error naming the file and libpng's reason,
// nothing from libpng on stderr (OpenCV's decoder lets libpng print "libpng error: ...").
TEST(ImageCodecTest, CorruptPngsAreOneErrorAndNothingFromLibpng) {
  const std::string png = Encode(".png", TestPicture(40, 50, 3, 21));
  const size_t idat = ChunkAt(png, "IDAT");
  const uint32_t length = ChunkLength(png, idat);
  std::string bad_crc = png;
  bad_crc[idat + 8 + length] ^= 0x24;  // the CRC
  std::string bad_data = png;
  bad_data[idat + 8 + length / 2] ^=
      0x24;  // the compressed data (the CRC fails after it)
  // OpenCV on it: libpng's own line on stderr, and no image.
  cv::Mat opencv;
  const std::string opencv_stderr =
      StderrOf([&] { opencv = OpenCvDecode(bad_crc, cv::IMREAD_COLOR); });
  EXPECT_TRUE(opencv.empty());
  EXPECT_NE(opencv_stderr.find("libpng error: IDAT: CRC error"), std::string::npos)
      << opencv_stderr;
  // Image data cut short (the chunks after it kept, lengths and CRCs right).
  const std::string cut = png.substr(0, idat) +
                          Chunk("IDAT", png.substr(idat + 8, length / 3)) +
                          png.substr(idat + 12 + length);
  ASSERT_NE(cut.find("IEND"), std::string::npos);
  // A chunk after the image data with a bad CRC (critical: OpenCV fails in png_read_end).
  const std::string bad_end = png.substr(0, png.size() - 12) +
                              Chunk("IEND", "").substr(0, 8) + std::string(4, '\0');
  for (const auto& [what, bytes, reason] :
       std::vector<std::tuple<std::string, std::string, std::string>>{
           {"bad CRC", bad_crc, "IDAT: CRC error"},
           {"bad data", bad_data, "IDAT: incorrect data check"},
           {"cut image data", cut, "Not enough image data"},
           {"bad IEND CRC", bad_end, "IEND: CRC error"}}) {
    for (int flags : {cv::IMREAD_GRAYSCALE, cv::IMREAD_COLOR, cv::IMREAD_UNCHANGED}) {
      EXPECT_TRUE(StderrOf([&, b = bytes, f = flags] {
                    EXPECT_TRUE(OpenCvDecode(b, f).empty()) << what;
                  }).size() > 0)
          << what << ": OpenCV leaves libpng's line";
      std::string error;
      EXPECT_EQ(StderrOf([&, b = bytes, f = flags] {
                  error = ErrorOf([&] { DecodeImage("b.png", b, f); });
                }),
                "")
          << what;
      EXPECT_EQ(error, "image 'b.png' holds corrupt PNG data ('" + reason +
                           "'): copy it again or remove it")
          << what;
      EXPECT_EQ(error.find('\n'), std::string::npos);
    }
  }
  // A bad CRC in an ancillary chunk: libpng skips the chunk with a warning, which OpenCV
  // prints and flexvi does not; the pixels are the same.
  const std::string text = Chunk("tEXt", std::string("Comment\0hello", 13));
  std::string bad_text = png.substr(0, idat) + text + png.substr(idat);
  bad_text[idat + 12] ^= 1;
  const std::string warned =
      StderrOf([&] { EXPECT_FALSE(OpenCvDecode(bad_text, cv::IMREAD_COLOR).empty()); });
  EXPECT_NE(warned.find("libpng warning"), std::string::npos) << warned;
  for (int flags : kOwnFlags) {
    cv::Mat reference, ours;
    StderrOf([&] { reference = OpenCvDecode(bad_text, flags); });
    EXPECT_EQ(StderrOf([&] { ours = DecodeImage("t.png", bad_text, flags); }), "");
    EXPECT_TRUE(Identical(ours, reference)) << "bad tEXt CRC, flags " << flags;
  }
}

TEST(ImageCodecTest, EncodingIsOpenCvsByteForByte) {
  const cv::Mat colour = TestPicture(31, 45, 3, 8), grey = TestPicture(31, 45, 1, 8);
  for (const cv::Mat& image : {colour, grey}) {
    for (const auto& [ext, params] : std::vector<std::pair<std::string, std::vector<int>>>{
             {".png", {}}, {".jpg", {cv::IMWRITE_JPEG_QUALITY, 85}}, {".jpg", {}}, {".png", {cv::IMWRITE_PNG_COMPRESSION, 9}}}) {
      std::vector<uchar> ours, reference;
      ASSERT_TRUE(EncodeImage(ext, image, &ours, params)) << ext;
      ASSERT_TRUE(cv::imencode(ext, image, reference, params)) << ext;
      EXPECT_EQ(ours, reference) << ext;
    }
  }
  std::vector<uchar> buf;
  EXPECT_THROW(EncodeImage(".nosuchformat", colour, &buf), cv::Exception) << "cv::imencode's exception";
  EXPECT_THROW(cv::imencode(".nosuchformat", colour, buf), cv::Exception);
}

// The mangled names image_codec.cc resolves are the functions this program, linked with
// libopencv_imgcodecs, calls.
TEST(ImageCodecTest, LoadedFunctionsAreOpenCvs) {
  std::vector<uchar> buf;
  EncodeImage(".png", TestPicture(4, 4, 1, 1), &buf);  // loads it
  ASSERT_TRUE(ImageCodecsLoaded());
  EXPECT_STREQ(ImageCodecsLibrary(), FLEXVI_IMGCODECS_SONAME);
  void* library = ::dlopen(ImageCodecsLibrary(), RTLD_NOW | RTLD_NOLOAD);
  ASSERT_NE(library, nullptr);
  Dl_info decode{}, encode{};
  ASSERT_NE(::dladdr(::dlsym(library, "_ZN2cv8imdecodeERKNS_11_InputArrayEi"), &decode), 0);
  ASSERT_NE(::dladdr(::dlsym(library, "_ZN2cv8imencodeERKNSt7__cxx1112basic_stringIcSt11char_traitsIcESaIcEEERKNS_"
                                      "11_InputArrayERSt6vectorIhSaIhEERKSB_IiSaIiEE"),
                     &encode),
            0);
  Dl_info linked_decode{}, linked_encode{};
  ASSERT_NE(::dladdr(reinterpret_cast<void*>(static_cast<cv::Mat (*)(cv::InputArray, int)>(&cv::imdecode)), &linked_decode), 0);
  ASSERT_NE(::dladdr(reinterpret_cast<void*>(&cv::imencode), &linked_encode), 0);
  EXPECT_STREQ(decode.dli_sname, linked_decode.dli_sname);
  EXPECT_STREQ(encode.dli_sname, linked_encode.dli_sname);
  EXPECT_EQ(decode.dli_saddr, linked_decode.dli_saddr);
  EXPECT_EQ(encode.dli_saddr, linked_encode.dli_saddr);
  ::dlclose(library);
}

// Today's messages for what cannot be decoded: truncated files (before any decoder) and
// corrupt ones.
TEST(ImageCodecTest, TruncatedAndCorruptJpegs) {
  const cv::Mat picture = TestPicture(64, 80, 3, 7);
  const std::string jpeg = Encode(".jpg", picture);
  const std::string truncated = jpeg.substr(0, jpeg.size() * 2 / 3);
  EXPECT_EQ(ErrorOf([&] { DecodeImage("t.jpg", truncated, cv::IMREAD_GRAYSCALE); }),
            "image 't.jpg' is a truncated JPEG (no end-of-image marker): copy it again or remove it");
  // Cut in the middle of the scan but ending with an end-of-image marker: libjpeg warns
  // (premature end of data); OpenCV would decode it with grey rows and print libjpeg's
  // warning on stderr. A file is refused with the warning as flexvi's one line.
  const std::string cut = truncated + "\xFF\xD9";
  ASSERT_GT(LibjpegWarnings(cut), 0);
  for (int flags : {cv::IMREAD_GRAYSCALE, cv::IMREAD_COLOR}) {
    ExpectOpenCvDecodes(cut, flags, "cut scan");
    const std::string error = ErrorOf([&] { DecodeImage("c.jpg", cut, flags); });
    EXPECT_EQ(error.rfind("image 'c.jpg' holds corrupt JPEG data (", 0), 0u) << error;
  }
  // Bytes flipped in the entropy-coded data (markers kept): corrupt-data warnings.
  std::string flipped = jpeg;
  const size_t scan = jpeg.rfind("\xFF\xDA");
  for (size_t i = scan + 40; i + 4 < jpeg.size(); i += 97)
    if (flipped[i] != '\xFF' && flipped[i - 1] != '\xFF' && (flipped[i] ^ 0x5A) != '\xFF')
      flipped[i] = static_cast<char>(flipped[i] ^ 0x5A);
  ASSERT_GT(LibjpegWarnings(flipped), 0);
  for (int flags : {cv::IMREAD_GRAYSCALE, cv::IMREAD_COLOR}) ExpectOpenCvDecodes(flipped, flags, "flipped bytes");
  // The same in the kinds of JPEG OpenCV used to decode for flexvi (CMYK, Exif-oriented,
  // progressive, read unchanged): libjpeg's warning on stderr from OpenCV, flexvi's one
  // line from flexvi.
  const auto flip_scan = [](std::string bytes) {
    for (size_t i = bytes.rfind("\xFF\xDA") + 40; i + 4 < bytes.size(); i += 97)
      if (bytes[i] != '\xFF' && bytes[i - 1] != '\xFF' && (bytes[i] ^ 0x5A) != '\xFF')
        bytes[i] = static_cast<char>(bytes[i] ^ 0x5A);
    return bytes;
  };
  for (const auto& [what, bytes] : std::vector<std::pair<std::string, std::string>>{
           {"CMYK", flip_scan(EncodeWithLibjpeg(picture, 1, 1, true))},
           {"Exif", flip_scan(WithExifOrientation(jpeg, 6))},
           {"progressive",
            flip_scan(Encode(".jpg", picture, {cv::IMWRITE_JPEG_PROGRESSIVE, 1}))},
           {"unchanged", flipped}}) {
    ASSERT_GT(LibjpegWarnings(bytes), 0) << what;
    for (int flags : {cv::IMREAD_GRAYSCALE, cv::IMREAD_COLOR, cv::IMREAD_UNCHANGED}) {
      EXPECT_NE(StderrOf([&, b = bytes, f = flags] { OpenCvDecode(b, f); }), "")
          << what << ": OpenCV prints";
      std::string error;
      EXPECT_EQ(StderrOf([&, b = bytes, f = flags] {
                  error = ErrorOf([&] { DecodeImage("c.jpg", b, f); });
                }),
                "")
          << what;
      EXPECT_EQ(error.rfind("image 'c.jpg' holds corrupt JPEG data (", 0), 0u)
          << what << ": " << error;
      EXPECT_EQ(error.find('\n'), std::string::npos) << error;
    }
  }
  // A frame header claiming zero lines: libjpeg's error, no image from either.
  std::string no_lines = jpeg;
  const size_t sof = jpeg.find("\xFF\xC0");
  ASSERT_NE(sof, std::string::npos);
  no_lines[sof + 5] = no_lines[sof + 6] = '\0';
  for (int flags : {cv::IMREAD_GRAYSCALE, cv::IMREAD_COLOR}) {
    ASSERT_TRUE(OpenCvDecode(no_lines, flags).empty());
    ExpectOpenCvDecodes(no_lines, flags, "zero lines");
    EXPECT_EQ(ErrorOf([&] { DecodeImage("z.jpg", no_lines, flags); }),
              "cannot decode image 'z.jpg' (corrupt or not an image): remove it from the set");
  }
  // A start and an end of image, nothing between.
  EXPECT_EQ(ErrorOf([] { DecodeImage("s.jpg", std::string("\xFF\xD8\xFF\xDA\xFF\xD9", 6), cv::IMREAD_GRAYSCALE); }),
            "cannot decode image 's.jpg' (corrupt or not an image): remove it from the set");
  EXPECT_EQ(ErrorOf([] { DecodeImage("e.jpg", "", cv::IMREAD_GRAYSCALE); }),
            "cannot decode image 'e.jpg' (corrupt or not an image): remove it from the set");
}

// The completeness check searched from the end says what its definition says (an FF D9
// after the last FF DA) on strings dense in FF, D9 and DA: fill bytes, markers at either
// end, overlapping pairs.
TEST(ImageCodecTest, CompletenessCheckIsItsDefinition) {
  std::mt19937 rng(11);
  const char alphabet[] = {'\xFF', '\xD9', '\xDA', '\x00', 'a'};
  int complete = 0, truncated = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    std::string bytes = "\xFF\xD8";
    const int n = 2 + static_cast<int>(rng() % 12);
    for (int i = 0; i < n; ++i) bytes += alphabet[rng() % 5];
    const size_t last_sos = bytes.rfind("\xFF\xDA");
    const bool expected = last_sos != std::string::npos && bytes.find("\xFF\xD9", last_sos) != std::string::npos;
    const std::string error = ErrorOf([&] { CheckImageComplete(bytes, "r.jpg"); });
    EXPECT_EQ(error == "(no error)", expected) << ::testing::PrintToString(bytes) << error;
    ++(expected ? complete : truncated);
  }
  EXPECT_GT(complete, 300);
  EXPECT_GT(truncated, 1000);
}

// Reading JPEGs and PNGs does not load OpenCV's imgcodecs; reading a BMP does. In a fresh
// process (a death test re-runs this program), whatever other tests loaded before.
TEST(ImageCodecTest, JpegsAndPngsDoNotLoadOpenCvsCodecs) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const std::string jpeg = Encode(".jpg", TestPicture(48, 64, 3, 1));
  const std::string png = Encode(".png", TestPicture(48, 64, 3, 1));
  const std::string bmp = Encode(".bmp", TestPicture(48, 64, 3, 1));
  EXPECT_EXIT(
      {
        bool ok = !ImageCodecsLoaded();
        ok = ok && DecodeImage("a.jpg", jpeg, cv::IMREAD_GRAYSCALE).rows == 48;
        ok = ok && DecodeImage("a.jpg", jpeg, cv::IMREAD_COLOR).channels() == 3;
        ok = ok && DecodeImage("a.png", png, cv::IMREAD_GRAYSCALE).rows == 48;
        ok = ok && DecodeImage("a.png", png, cv::IMREAD_UNCHANGED).channels() == 3;
        ok = ok && !ImageCodecsLoaded();
        ok = ok && DecodeImage("a.bmp", bmp, cv::IMREAD_GRAYSCALE).rows == 48;
        ok = ok && ImageCodecsLoaded();
        std::exit(ok ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "");
}

TEST(ImageCodecRealTest, CapturedJpegsAsOpenCvDecodesThem) {
  const std::string dir = std::string(FLEXVI_SHARED_DATA) + "/stereo-chessboard-9x7";
  if (!fs::exists(dir)) GTEST_SKIP() << "no real data at " << dir << " (../shared/data): nothing to compare";
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().extension() == ".jpg") files.push_back(entry.path().string());
  std::sort(files.begin(), files.end());
  EXPECT_EQ(files.size(), 240u) << "the README's 120 pairs";
  for (const auto& f : files)
    ExpectDirectAndIdentical(ReadFile(f), f, {cv::IMREAD_GRAYSCALE, cv::IMREAD_COLOR});
}

}  // namespace
}  // namespace flexvi
