#include "flexvi/io/camera_yaml.h"

#include <gtest/gtest.h>

#include <filesystem>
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

}  // namespace
}  // namespace flexvi
