// The header reader against OpenCV's encoders: the size it reads is the size encoded.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <random>

#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>

#include "flexvi/core/error.h"
#include "flexvi/image/image_codec.h"
#include "flexvi/core/files.h"
#include "flexvi/image/image_header.h"
#include "flexvi/testing/sparse_file.h"

namespace flexvi {
namespace {

namespace fs = std::filesystem;

std::string Encode(const std::string& ext, const cv::Mat& image) {
  std::vector<uchar> buf;
  EXPECT_TRUE(cv::imencode(ext, image, buf)) << ext;
  return std::string(buf.begin(), buf.end());
}

TEST(ImageHeader, SizeOfEveryFormatMatchesTheEncodedImage) {
  for (const char* ext : {".png", ".jpg", ".bmp", ".tif", ".pgm", ".ppm"}) {
    const bool colour = std::string(ext) == ".ppm";
    for (const cv::Size size : {cv::Size(37, 21), cv::Size(640, 3), cv::Size(1, 300)}) {
      const cv::Mat image(size, colour ? CV_8UC3 : CV_8UC1, cv::Scalar::all(90));
      int64_t w = 0, h = 0;
      ASSERT_TRUE(ImageSizeFromHeader(Encode(ext, image), &w, &h)) << ext;
      EXPECT_EQ(w, size.width) << ext;
      EXPECT_EQ(h, size.height) << ext;
    }
  }
  int64_t w = 0, h = 0;
  EXPECT_FALSE(ImageSizeFromHeader("junk", &w, &h));
  EXPECT_FALSE(ImageSizeFromHeader(std::string("\xff\xd8\xff", 3), &w, &h));
}

// A PNG whose header claims 20000 x 15059 is refused before decoding (its pixel data is
// not even there).
TEST(ImageHeader, HugeImageRefusedFromItsHeader) {
  std::string png = Encode(".png", cv::Mat(8, 8, CV_8UC1, cv::Scalar(0)));
  const uint32_t w = 20000, h = 15059;
  for (int k = 0; k < 4; ++k) {
    png[16 + k] = static_cast<char>((w >> (24 - 8 * k)) & 0xff);
    png[20 + k] = static_cast<char>((h >> (24 - 8 * k)) & 0xff);
  }
  EXPECT_THROW(RequireImageSizeWithinLimit("huge.png", png), Error);
  EXPECT_THROW(DecodeImage("huge.png", png, cv::IMREAD_GRAYSCALE), Error);
  EXPECT_EQ(DecodeImage("small.png", Encode(".png", cv::Mat(8, 8, CV_8UC1, cv::Scalar(0))), cv::IMREAD_GRAYSCALE).rows,
            8);
  EXPECT_THROW(DecodeImage("junk.png", "junk", cv::IMREAD_GRAYSCALE), Error);
}

// Attack round 3: FF 00 where a marker should be is no segment to jump over (libjpeg
// skips it as stray bytes): a decoy frame after it hid a 32000 x 32000 frame header,
// decoded at 1 GB. The header is refused, not read as the decoy's.
TEST(ImageHeader, JpegStrayBytesBeforeAMarkerAreRefused) {
  const std::string jpeg = Encode(".jpg", cv::Mat(100, 100, CV_8UC1, cv::Scalar(90)));
  int64_t w = 0, h = 0;
  ASSERT_TRUE(ImageSizeFromHeader(jpeg, &w, &h));
  // After SOI (FF D8): FF 00, then two bytes a length jump would take as the length, then
  // the real file (its own markers).
  std::string decoy = jpeg.substr(0, 2) + std::string("\xFF\x00\x00\x10", 4) + jpeg.substr(2);
  EXPECT_FALSE(ImageSizeFromHeader(decoy, &w, &h));
  EXPECT_THROW(RequireImageSizeWithinLimit("decoy.jpg", decoy), Error);
}

// Every other format OpenCV 4.6 decodes: its size read from the header as the encoder
// wrote it, or the file refused before decoding (a PAM file bypassed the limit: 301 MP
// decoded, 979 MB).
TEST(ImageHeader, OtherFormatsReadOrRefused) {
  for (const char* ext : {".pam", ".pfm", ".webp", ".ras", ".pbm", ".pnm"}) {
    for (const cv::Size size : {cv::Size(37, 21), cv::Size(640, 3)}) {
      const bool colour = std::string(ext) == ".webp" || std::string(ext) == ".ras";
      const cv::Mat image(size, colour ? CV_8UC3 : CV_8UC1, cv::Scalar::all(90));
      int64_t w = 0, h = 0;
      ASSERT_TRUE(ImageSizeFromHeader(Encode(ext, image), &w, &h)) << ext;
      EXPECT_EQ(w, size.width) << ext;
      EXPECT_EQ(h, size.height) << ext;
    }
  }
  const std::string pam = "P7\nWIDTH 20000\nHEIGHT 15050\nDEPTH 1\nMAXVAL 255\nENDHDR\n" + std::string(64, '\0');
  EXPECT_THROW(RequireImageSizeWithinLimit("big.pam", pam), Error);
  EXPECT_THROW(DecodeImage("big.pam", pam, cv::IMREAD_GRAYSCALE), Error);
  // Numbers as OpenCV's PAM reader takes them (strtol, base 0): 0x4e20 is 20000.
  EXPECT_THROW(RequireImageSizeWithinLimit("hex.pam", "P7\nWIDTH 0x4e20\nHEIGHT 15050\nDEPTH 1\nMAXVAL 255\nENDHDR\n"), Error);
  // A PGM comment ends at a CR for OpenCV: the size after it is the one decoded.
  EXPECT_THROW(RequireImageSizeWithinLimit("cr.pgm", "P5\n#\r20000 15050\n255\n"), Error);
  // A BigTIFF directory is read too.
  std::string big("II+\0\x08\0\0\0\x10\0\0\0\0\0\0\0", 16);
  const auto le = [](uint64_t v, int n) {
    std::string out;
    for (int k = 0; k < n; ++k) out += static_cast<char>((v >> (8 * k)) & 0xff);
    return out;
  };
  big += le(2, 8) + le(256, 2) + le(4, 2) + le(1, 8) + le(20000, 8) + le(257, 2) + le(4, 2) + le(1, 8) + le(15050, 8);
  int64_t w = 0, h = 0;
  ASSERT_TRUE(ImageSizeFromHeader(big, &w, &h));
  EXPECT_EQ(w, 20000);
  EXPECT_EQ(h, 15050);
  for (const char* ext : {".hdr", ".jp2"}) {
    const std::string bytes = Encode(ext, cv::Mat(64, 64, CV_8UC3, cv::Scalar::all(90)));
    EXPECT_FALSE(UnreadImageFormat(bytes).empty()) << ext;
    try {
      RequireImageSizeWithinLimit(std::string("x") + ext, bytes);
      ADD_FAILURE() << ext << " was not refused";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("file: flexvi reads PNG, JPEG"), std::string::npos) << e.what();
    }
  }
}

// The header readers never accept a size other than the one OpenCV decodes: headers of
// every format read, with bytes of their first 48 changed at random, are either refused
// or decoded by cv::imdecode to the size read.
TEST(ImageHeader, MutatedHeadersAreRefusedOrReadAsOpenCvDecodes) {
  std::mt19937 rng(5);
  int read = 0, decoded = 0;
  for (const char* ext : {".png", ".bmp", ".tif", ".pgm", ".ppm", ".pam", ".pfm", ".webp", ".ras", ".jpg"}) {
    const bool grey = std::string(ext) == ".pgm";
    const std::string original = Encode(ext, cv::Mat(12, 17, grey ? CV_8UC1 : CV_8UC3, cv::Scalar(20, 90, 200)));
    for (int trial = 0; trial < 300; ++trial) {
      std::string bytes = original;
      const int changes = 1 + static_cast<int>(rng() % 3);
      for (int c = 0; c < changes; ++c) {
        const size_t at = rng() % std::min<size_t>(48, bytes.size());
        bytes[at] = rng() % 4 == 0 ? static_cast<char>(rng()) : static_cast<char>("0123456789 \n#x"[rng() % 15]);
      }
      int64_t w = 0, h = 0;
      if (!ImageSizeFromHeader(bytes, &w, &h)) continue;
      ++read;
      if (w * h > 4096) continue;  // a size cv::imdecode would take a while to fill
      cv::Mat image;
      try {
        image = cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8U, bytes.data()), cv::IMREAD_UNCHANGED);
      } catch (const cv::Exception&) {
      }
      if (image.empty()) continue;
      ++decoded;
      EXPECT_EQ(image.cols, w) << ext << " trial " << trial;
      EXPECT_EQ(image.rows, h) << ext << " trial " << trial;
    }
  }
  EXPECT_GT(read, 1000);
  EXPECT_GT(decoded, 500);
}

// Attack round 3: a sparse 1 GiB file named like an image is refused from its header,
// before it is read.
TEST(ImageHeader, PaddedFileIsRefusedFromItsHeaderBeforeItIsRead) {
  const std::string png = (fs::temp_directory_path() / ("flexvi_padded_" + std::to_string(::getpid()) + ".png")).string();
  {
    // A real 8 x 8 PNG's header, then 1 GiB of nothing.
    const std::string header("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR\0\0\0\x08\0\0\0\x08\x08\0\0\0\0", 29);
    const int fd = ::open(png.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::write(fd, header.data(), header.size()), static_cast<ssize_t>(header.size()));
    ASSERT_EQ(::ftruncate(fd, off_t{1} << 30), 0);
    ::close(fd);
  }
  std::string message;
  try {
    ReadImageFile(png);
  } catch (const Error& e) {
    message = e.what();
  }
  fs::remove(png);
  EXPECT_NE(message.find("far more than a 8x8 image needs"), std::string::npos) << "a padded PNG was read: " << message;
}

}  // namespace
}  // namespace flexvi

namespace flexvi {
namespace {

// The duplicate check of core/files.h judges the header of files alike in their first 4 MiB
// through the check this area registers: two sparse 1 GiB files without a header are
// refused before either is read whole (12 of them held a service worker for 5 minutes).
TEST(ImageHeader, DuplicateCheckJudgesHeadersBeforeReadingSparseFilesWhole) {
  const auto dir = std::filesystem::temp_directory_path() / ("flexvi_head_check_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::vector<std::string> sparse;
  for (int k = 0; k < 2; ++k) {
    sparse.push_back((dir / ("z" + std::to_string(k) + ".png")).string());
    ASSERT_TRUE(testing::WriteSparseFile(sparse.back(), (int64_t{1} << 30) - 1, static_cast<char>(k)));
  }
  try {
    RequireDistinctImages(sparse);
    ADD_FAILURE() << "two header-less sparse files passed";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "cannot decode image '" + sparse[0] + "' (corrupt or not an image): remove it from the set");
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace flexvi
