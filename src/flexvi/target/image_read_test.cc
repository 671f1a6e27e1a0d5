// The header reader against OpenCV's encoders: the size it reads is the size encoded.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "flexvi/core/error.h"
#include "flexvi/core/image_header.h"
#include "flexvi/target/detect.h"

namespace flexvi {
namespace {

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

}  // namespace
}  // namespace flexvi
