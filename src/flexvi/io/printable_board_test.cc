#include "flexvi/io/printable_board.h"

#include <gtest/gtest.h>

#include <vector>

#include "flexvi/core/error.h"
#include "flexvi/image/image_codec.h"

namespace flexvi {
namespace {

// Centres (darkness-weighted, pixels) of the black runs along one row or column.
std::vector<double> BlackRunCentres(const cv::Mat& image, bool along_row, int index) {
  const int n = along_row ? image.cols : image.rows;
  std::vector<double> centres;
  double sum = 0, moment = 0;
  for (int i = 0; i <= n; ++i) {
    const double d = i < n ? 1 - (along_row ? image.at<uint8_t>(index, i) : image.at<uint8_t>(i, index)) / 255.0 : 0;
    if (d > 0) {
      sum += d;
      moment += d * (i + 0.5);
    } else if (sum > 0) {
      centres.push_back(moment / sum);
      sum = moment = 0;
    }
  }
  return centres;
}

// 20 mm squares at 300 dpi are 236.22 pixels (20 / 25.4 * 300), not a rounded 236: the
// squares' centres along a row and a column step by two squares to a hundredth of a pixel.
TEST(PrintableBoardTest, ChessboardSquaresKeepTheirSizeAtTheDpi) {
  const Pattern p = Pattern::Parse("chessboard:9x7:20");
  const double px_per_mm = 300 / 25.4;
  const cv::Mat image = DrawChessboard(p, px_per_mm);
  const double square = 20 * px_per_mm;  // 236.2205
  EXPECT_EQ(image.cols, 2835);           // 12 squares: 10 and a margin of one a side
  EXPECT_EQ(image.rows, 2362);           // 10 squares
  for (bool along_row : {true, false}) {
    const int index = static_cast<int>(1.5 * square);  // the middle of the first row (column) of squares
    const std::vector<double> c = BlackRunCentres(image, along_row, index);
    ASSERT_EQ(c.size(), along_row ? 5u : 4u);  // black squares 0, 2, ...
    EXPECT_NEAR(c.front(), 1.5 * square, 0.01);
    for (size_t k = 1; k < c.size(); ++k) EXPECT_NEAR(c[k] - c[k - 1], 2 * square, 0.01) << k;
  }
  // A square's darkness sums to its area: the shaded edges keep the size exact.
  double black = 0;
  for (int i = 0; i < image.cols; ++i) black += 1 - image.at<uint8_t>(static_cast<int>(1.5 * square), i) / 255.0;
  EXPECT_NEAR(black, 5 * square, 0.05);
  EXPECT_THROW(DrawChessboard(Pattern::Parse("charuco:11x8:20:15:DICT_5X5_100"), px_per_mm), Error);
  EXPECT_THROW(DrawChessboard(p, 0.3), Error);  // 6 pixels a square
}

TEST(PrintableBoardTest, SvgIsInMillimetres) {
  for (const char* text : {"chessboard:9x7:20", "chessboard:9x7:2cm", "chessboard:9x7:0.02m"}) {
    const std::string svg = ChessboardSvg(Pattern::Parse(text));
    EXPECT_NE(svg.find("width=\"240mm\" height=\"200mm\" viewBox=\"0 0 240 200\""), std::string::npos) << text;
    EXPECT_NE(svg.find("<rect x=\"20\" y=\"20\" width=\"20\" height=\"20\"/>"), std::string::npos) << text;
  }
  const std::string inch = ChessboardSvg(Pattern::Parse("chessboard:4x3:1in"));
  EXPECT_NE(inch.find("width=\"177.8mm\" height=\"152.4mm\""), std::string::npos);  // 7 x 6 squares of 25.4 mm
}

TEST(PrintableBoardTest, PngCarriesItsDpi) {
  const cv::Mat image = DrawChessboard(Pattern::Parse("chessboard:4x3:20"), 100 / 25.4);
  std::vector<unsigned char> bytes;
  ASSERT_TRUE(EncodeImage(".png", image, &bytes));
  const std::string png(bytes.begin(), bytes.end());
  EXPECT_EQ(PngDpi(png), 0);  // OpenCV writes none
  const std::string with = PngWithDpi(png, 300);
  EXPECT_NEAR(PngDpi(with), 300, 0.0127);  // 11811 pixels a metre: within half of one
  // Replaced, not added to; the pixels unchanged.
  const std::string again = PngWithDpi(with, 600);
  EXPECT_NEAR(PngDpi(again), 600, 0.0127);
  EXPECT_EQ(again.size(), with.size());
  const cv::Mat decoded = DecodeImageBytes(again, -1);
  ASSERT_EQ(decoded.size(), image.size());
  EXPECT_EQ(cv::norm(decoded, image, cv::NORM_INF), 0);
  EXPECT_THROW(PngWithDpi("not a png", 300), Error);
}

}  // namespace
}  // namespace flexvi
