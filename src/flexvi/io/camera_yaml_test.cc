#include "flexvi/io/camera_yaml.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <utility>
#include <vector>
#include <opencv2/core.hpp>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/synth/render.h"

namespace flexvi {
namespace {

TEST(CameraYamlTest, OpenCVReadsWhatWeWriteAndWeReadItBack) {
  MonoCalibrationResult r;
  r.camera = ExampleCamera();
  r.rms_px = 0.123;
  r.views.resize(3);
  const std::string path = std::filesystem::temp_directory_path() / "flexvi_camera_yaml_test.yaml";
  WriteFileAtomically(path, CameraCalibrationToOpenCVYaml(r, Pattern::Parse("chessboard:9x7:20")));
  // cv::FileStorage, as OpenCV's calibration sample reads it.
  cv::FileStorage fs(path, cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat k, d;
  fs["camera_matrix"] >> k;
  fs["distortion_coefficients"] >> d;
  EXPECT_DOUBLE_EQ(k.at<double>(0, 0), r.camera.fx());
  EXPECT_DOUBLE_EQ(k.at<double>(1, 2), r.camera.cy());
  EXPECT_EQ(d.total(), 5u);
  EXPECT_DOUBLE_EQ(d.at<double>(4), r.camera.params()[8]);
  EXPECT_DOUBLE_EQ(static_cast<double>(fs["avg_reprojection_error"]), 0.123);
  EXPECT_EQ(static_cast<int>(fs["image_width"]), 1360);
  EXPECT_EQ(static_cast<std::string>(fs["unit"]), "mm");
  const Camera back = ReadOpenCVCamera(path);
  for (int i = 0; i < kNumIntrinsics; ++i) EXPECT_DOUBLE_EQ(back.params()[i], r.camera.params()[i]);
  std::filesystem::remove(path);
}

TEST(CameraYamlTest, RosCameraInfoHasTheKeys) {
  const std::string text = CameraToRosCameraInfoYaml(ExampleCamera(), "left");
  for (const char* key : {"image_width: 1360", "camera_name: left", "distortion_model: plumb_bob",
                          "projection_matrix:", "rectification_matrix:"})
    EXPECT_NE(text.find(key), std::string::npos) << key;
}

TEST(CameraYamlTest, MissingOrBadFilesAreErrors) {
  EXPECT_THROW(ReadOpenCVCamera("/nonexistent/camera.yaml"), Error);
  const std::string path = std::filesystem::temp_directory_path() / "flexvi_bad.yaml";
  WriteFileAtomically(path, "%YAML:1.0\n---\nfoo: 1\n");
  EXPECT_THROW(ReadOpenCVCamera(path), Error);
  WriteFileAtomically(path, "\x01\x02 garbage {{{");
  EXPECT_THROW(ReadOpenCVCamera(path), Error);
  std::filesystem::remove(path);
}


// Issue 24 round three: OpenCV's reader texts ("(parseTag)", "(skipSpaces)", "(nelems ==
// m.total()*m.channels())") became flexvi's reasons, naming the file and what to do.
TEST(CameraYamlTest, OpenCVParserTextsBecomeReasons) {
  const std::string head = "%YAML:1.0\n---\nimage_width: 680\nimage_height: 512\n";
  const auto matrix = [](const std::string& key, const std::string& dt, const std::string& data) {
    return key + ": !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: " + dt + "\n   data: " + data + "\n";
  };
  const std::string k9 = "[ 1300, 0, 340, 0, 1300, 256, 0, 0, 1 ]";
  const std::string dist = "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
                           "   data: [ 0, 0, 0, 0, 0 ]\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {head + matrix("camera_matrix", "d", "[ 1300, 0, 340 ]") + dist,
       "'c.yaml' has no 3x3 matrix camera_matrix (its data has 3 numbers; 3x3 needs 9): check the file"},
      {head + matrix("camera_matrix", "d", "[ \"abc\", 0, 340, 0, 1300, 256, 0, 0, 1 ]") + dist,
       "(its data holds a value that is not a number)"},
      {head + matrix("camera_matrix", "zz", k9) + dist, "a matrix's dt is not an OpenCV element type"},
      {head + matrix("camera_matrix", "d", "!!binary |\n     AAAAAAAA") + dist,
       "binary (base64) data, which flexvi does not read"},
      {"%YAML:1.0\n---\nimage_width:\t680\n\timage_height: 512\n",
       "cannot parse 'c.yaml' as an OpenCV YAML/XML file: a tab or a stray character where YAML wants spaces"},
      {"", "cannot parse 'c.yaml' as an OpenCV YAML/XML file: it is empty; give a camera or stereo file"},
      {"<?xml version=\"1.0\"?>\n<!DOCTYPE a [<!ENTITY e SYSTEM \"/etc/passwd\">]>\n<opencv_storage>\n"
       "<image_width>&e;</image_width></opencv_storage>\n",
       "a malformed XML tag, or a DOCTYPE or entity"},
      {"not gzip", "it is not YAML (first line %YAML:1.0), XML or JSON text"},
  };
  for (const auto& [text, want] : cases) {
    std::string why;
    try {
      ParseOpenCVCamera(text, "c.yaml");
    } catch (const Error& e) {
      why = e.what();
    }
    EXPECT_NE(why.find(want), std::string::npos) << "want '" << want << "' in: " << why;
    for (const char* opencv : {"nelems", "parseTag", "skipSpaces", "(buf)", "base64decoder", "readRawData",
                               "Unsupported file storage", "Invalid data type"})
      EXPECT_EQ(why.find(opencv), std::string::npos) << why;
  }
}

}  // namespace
}  // namespace flexvi
