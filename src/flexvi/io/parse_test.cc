// The readers of camera, stereo and point files against hostile input.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "flexvi/core/error.h"
#include "flexvi/io/camera_yaml.h"
#include "flexvi/io/point_csv.h"
#include "flexvi/io/stereo_yaml.h"

namespace flexvi {
namespace {

std::string Matrix(const std::string& key, int rows, int cols, const std::string& data) {
  return key + ": !!opencv-matrix\n   rows: " + std::to_string(rows) + "\n   cols: " + std::to_string(cols) +
         "\n   dt: d\n   data: [ " + data + " ]\n";
}

std::string CameraText(const std::string& k, const std::string& d, int nd = 5) {
  return "%YAML:1.0\n---\nimage_width: 1360\nimage_height: 1024\n" + Matrix("camera_matrix", 3, 3, k) +
         Matrix("distortion_coefficients", nd, 1, d);
}

const char* kK = "2600., 0., 684., 0., 2598., 506., 0., 0., 1.";

std::string StereoText(const std::string& t) {
  return "%YAML:1.0\n---\nimage_width: 1360\nimage_height: 1024\n" + Matrix("M1", 3, 3, kK) +
         Matrix("D1", 1, 5, "0, 0, 0, 0, 0") + Matrix("M2", 3, 3, kK) + Matrix("D2", 1, 5, "0, 0, 0, 0, 0") +
         Matrix("R", 3, 3, "1, 0, 0, 0, 1, 0, 0, 0, 1") + Matrix("T", 3, 1, t) + "unit: mm\n";
}

TEST(CameraParseTest, AGoodFileIsRead) {
  const Camera c = ParseOpenCVCamera(CameraText(kK, "-0.1, 0.2, 0.001, -0.002, 0.01"), "c.yaml");
  EXPECT_EQ(c.width(), 1360);
  EXPECT_DOUBLE_EQ(c.fx(), 2600);
  EXPECT_DOUBLE_EQ(c.cy(), 506);
  EXPECT_DOUBLE_EQ(c.Distortion()[4], 0.01);
  std::string unit;
  const StereoRig rig = ParseStereoRig(StereoText("-250, 1, 2"), "s.yaml", &unit);
  EXPECT_DOUBLE_EQ(rig.T_right_left.translation().x(), -250);
  EXPECT_EQ(unit, "mm");
}

TEST(CameraParseTest, BadCamerasAreErrors) {
  const std::string zero5 = "0, 0, 0, 0, 0";
  for (const std::string& bad : std::vector<std::string>{
           CameraText("2600., 0., 684., 0., 2598., 506., 0., 0., 2.", zero5),  // K[2][2] != 1
           CameraText("2600., 0., 684., 0., 2598., 506., 0.1, 0., 1.", zero5),
           CameraText("2600., 5., 684., 0., 2598., 506., 0., 0., 1.", zero5),  // skew
           CameraText(kK, "0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0", 15),  // 15 coefficients
           CameraText(kK, "0, 0, 0", 3),
           CameraText(kK, ".nan, 0, 0, 0, 0"),                                  // NaN distortion
           CameraText(kK, "0, .inf, 0, 0, 0"),
           CameraText("-2600., 0., 684., 0., 2598., 506., 0., 0., 1.", zero5),
           "%YAML:1.0\n---\nimage_width: 1e300\nimage_height: 1024\n" + Matrix("camera_matrix", 3, 3, kK) +
               Matrix("distortion_coefficients", 5, 1, zero5),
           "%YAML:1.0\n---\nimage_width: 1360\nimage_height: 1024\n" + Matrix("camera_matrix", 100000, 100000, kK) +
               Matrix("distortion_coefficients", 5, 1, zero5),
           "%YAML:1.0\n---\nimage_width: 1360\nimage_height: 1024\ncamera_matrix: \"text\"\n",
           "%YAML:1.0\n---\nimage_width: 1360\nimage_height: 1024\ncamera_matrix: [1, 2]\n",
       })
    EXPECT_THROW(ParseOpenCVCamera(bad, "c.yaml"), Error) << bad;
}

TEST(CameraParseTest, DeepNestingIsRefusedBeforeOpenCVParses) {
  // OpenCV's parsers recurse per level: 40,000 levels overflowed the stack.
  const int n = 40000;
  for (const std::string& deep : std::vector<std::string>{
           "%YAML:1.0\n---\na: " + std::string(n, '[') + std::string(n, ']') + "\n",
        "%YAML:1.0\n---\na: " + std::string(n, '{'),
        "%YAML:1.0\n---\na:\n" + [&] {
          std::string s;
          for (int i = 0; i < n; ++i) s += "- ";
          return s + "1\n";
        }(),
        "<?xml version=\"1.0\"?>\n<opencv_storage>" + [&] {
          std::string s;
          for (int i = 0; i < n; ++i) s += "<a>";
          return s;
        }(),
        "{\"a\": " + std::string(n, '[')}) {
    EXPECT_THROW(ParseOpenCVCamera(deep, "deep.yaml"), Error);
    EXPECT_THROW(ParseStereoRig(deep, "deep.yaml"), Error);
  }
  // Brackets inside comments and quoted strings do not count.
  EXPECT_NO_THROW(ParseOpenCVCamera(CameraText(kK, "0, 0, 0, 0, 0") + "# " + std::string(200, '[') +
                                        "\nnote: \"" + std::string(200, '{') + "\"\n",
                                    "c.yaml"));
}

TEST(StereoParseTest, BadRigsAreErrors) {
  for (const std::string& bad : std::vector<std::string>{StereoText("0, 0, 0"), StereoText(".nan, 0, 0"), StereoText("1e300, 0, 0")})
    EXPECT_THROW(ParseStereoRig(bad, "s.yaml"), Error) << bad;
  std::string text = StereoText("-250, 1, 2");
  text.replace(text.find("unit: mm"), 8, "unit: \"mm\\nsystem('x')\"");
  EXPECT_THROW(ParseStereoRig(text, "s.yaml"), Error);
}

// Found by fuzz_camera_yaml and fuzz_stereo_yaml: NUL bytes inside an XML file made
// OpenCV's parser read past its buffer (SEGV); a top-level sequence made OpenCV throw its
// own exception from the key lookup.
TEST(StereoParseTest, FuzzFindingsAreErrors) {
  std::string nul = "<?xml version=\"1.0\"?>\n<opencv_storage>\n<image_width>";
  nul += std::string(40, '\0') + "1360</image_width>\n</opencv_storage>\n";
  const std::string sequence = "%YAML:1.0\n---\n- 1\n- 2\n";
  for (const std::string& bad : {nul, sequence}) {
    EXPECT_THROW(ParseOpenCVCamera(bad, "c.yaml"), Error);
    EXPECT_THROW(ParseStereoRig(bad, "s.yaml"), Error);
  }
}

TEST(PointCsvTest, FourNumbersALine) {
  const auto p = ParsePointPairsCsv("xl,yl,xr,yr\n700,500,650,500\n# c\n700 500 650 500\n 1.5 , 2 ,3,4\r\n", "p.csv");
  ASSERT_EQ(p.size(), 3u);
  // Blank-separated numbers are four numbers, not (700, 0, 50, 0).
  EXPECT_EQ(p[1].first, Eigen::Vector2d(700, 500));
  EXPECT_EQ(p[1].second, Eigen::Vector2d(650, 500));
  EXPECT_EQ(p[2].first, Eigen::Vector2d(1.5, 2));
  for (const char* bad : {"1,2,3\n", "1,2,3,4,5\n", "1abc,2,3,4\n", "1,2,3,nan\n", "1,2,3,\n", "1,2,3,4\nxl,yl,xr,yr\n",
                          "1;2;3;4\n", "1e300,2,3,4\n"})
    EXPECT_THROW(ParsePointPairsCsv(bad, "p.csv"), Error) << bad;
}

}  // namespace
}  // namespace flexvi
