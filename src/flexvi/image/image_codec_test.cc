// The image codec against OpenCV on the same input: the JPEGs decoded directly are pixel
// for pixel cv::imdecode's; everything else is cv::imdecode's and cv::imencode's answer.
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
#include <vector>

extern "C" {
#include <jpeglib.h>
}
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
// other than 4:2:0 and 4:4:4, and CMYK.
std::string EncodeWithLibjpeg(const cv::Mat& image, int h_samp, int v_samp, bool cmyk = false) {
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

// Decoded directly, to cv::imdecode's pixels, for both flags flexvi reads with.
void ExpectDirectAndIdentical(const std::string& bytes, const std::string& what) {
  for (int flags : {cv::IMREAD_GRAYSCALE, cv::IMREAD_COLOR}) {
    const cv::Mat reference = OpenCvDecode(bytes, flags);
    ASSERT_FALSE(reference.empty()) << what;
    cv::Mat ours;
    EXPECT_TRUE(DecodeJpegDirectly(bytes, flags, &ours)) << what << " flags " << flags;
    EXPECT_TRUE(Identical(ours, reference)) << what << " flags " << flags;
    EXPECT_TRUE(Identical(DecodeImage("a.jpg", bytes, flags), reference)) << what << " flags " << flags;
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

// An APP1 segment holding Exif data with orientation 6 ("rotate 90 degrees clockwise"),
// inserted after the start-of-image marker.
std::string WithExifOrientation(const std::string& jpeg, int orientation) {
  std::string tiff("II*\0\x08\0\0\0", 8);                         // little-endian, IFD0 at offset 8
  tiff += std::string("\x01\0", 2);                               // one entry
  tiff += std::string("\x12\x01\x03\0\x01\0\0\0", 8);             // Orientation, SHORT, count 1
  tiff += std::string(1, static_cast<char>(orientation)) + std::string("\0\0\0", 3);
  tiff += std::string("\0\0\0\0", 4);                             // no next IFD
  const std::string payload = std::string("Exif\0\0", 6) + tiff;
  const size_t length = payload.size() + 2;
  const std::string segment = std::string("\xFF\xE1", 2) + static_cast<char>(length >> 8) +
                              static_cast<char>(length & 0xFF) + payload;
  return jpeg.substr(0, 2) + segment + jpeg.substr(2);
}

TEST(ImageCodecTest, ExifOrientationIsOpenCvs) {
  const cv::Mat picture = TestPicture(24, 40, 3, 3);
  const std::string rotated = WithExifOrientation(Encode(".jpg", picture), 6);
  for (int flags : {cv::IMREAD_GRAYSCALE, cv::IMREAD_COLOR}) {
    const cv::Mat reference = OpenCvDecode(rotated, flags);
    ASSERT_EQ(reference.rows, 40) << "OpenCV applies the orientation";
    ASSERT_EQ(reference.cols, 24);
    ExpectOpenCvDecodes(rotated, flags, "Exif orientation 6");
    EXPECT_TRUE(Identical(DecodeImage("r.jpg", rotated, flags), reference));
  }
}

TEST(ImageCodecTest, CmykJpegIsOpenCvs) {
  const std::string cmyk = EncodeWithLibjpeg(TestPicture(21, 33, 3, 4), 1, 1, true);
  ASSERT_EQ(LayoutOf(cmyk).components, 4);
  for (int flags : {cv::IMREAD_GRAYSCALE, cv::IMREAD_COLOR}) {
    ASSERT_FALSE(OpenCvDecode(cmyk, flags).empty());
    ExpectOpenCvDecodes(cmyk, flags, "CMYK");
  }
}

TEST(ImageCodecTest, OtherFlagsAndFormatsAreOpenCvs) {
  const cv::Mat colour = TestPicture(33, 48, 3, 6);
  const std::string jpeg = Encode(".jpg", colour);
  for (int flags : std::vector<int>{cv::IMREAD_UNCHANGED, cv::IMREAD_ANYCOLOR, cv::IMREAD_REDUCED_GRAYSCALE_2, cv::IMREAD_REDUCED_COLOR_4,
                    cv::IMREAD_GRAYSCALE | cv::IMREAD_IGNORE_ORIENTATION, cv::IMREAD_ANYDEPTH}) {
    ASSERT_FALSE(OpenCvDecode(jpeg, flags).empty()) << flags;
    ExpectOpenCvDecodes(jpeg, flags, "JPEG with flags " + std::to_string(flags));
  }
  for (const char* ext : {".png", ".bmp", ".tif", ".pgm", ".ppm"}) {
    const cv::Mat image = std::string(ext) == ".pgm" ? TestPicture(19, 23, 1, 2) : colour;
    for (int flags : {cv::IMREAD_GRAYSCALE, cv::IMREAD_COLOR, cv::IMREAD_UNCHANGED})
      ExpectOpenCvDecodes(Encode(ext, image), flags, std::string(ext) + " flags " + std::to_string(flags));
  }
  EXPECT_TRUE(ImageCodecsLoaded());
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

// Reading JPEGs does not load OpenCV's imgcodecs; reading a PNG does. In a fresh process
// (a death test re-runs this program), whatever other tests loaded before.
TEST(ImageCodecTest, JpegsDoNotLoadOpenCvsCodecs) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const std::string jpeg = Encode(".jpg", TestPicture(48, 64, 3, 1));
  const std::string png = Encode(".png", TestPicture(48, 64, 3, 1));
  EXPECT_EXIT(
      {
        bool ok = !ImageCodecsLoaded();
        ok = ok && DecodeImage("a.jpg", jpeg, cv::IMREAD_GRAYSCALE).rows == 48;
        ok = ok && DecodeImage("a.jpg", jpeg, cv::IMREAD_COLOR).channels() == 3;
        ok = ok && !ImageCodecsLoaded();
        ok = ok && DecodeImage("a.png", png, cv::IMREAD_GRAYSCALE).rows == 48;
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
  for (const auto& f : files) ExpectDirectAndIdentical(ReadFile(f), f);
}

}  // namespace
}  // namespace flexvi
