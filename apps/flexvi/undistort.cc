// flexvi undistort: images without lens distortion, through OpenCV's remap.
#include <filesystem>
#include <memory>

#include <Eigen/Core>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgcodecs.hpp>  // the IMREAD_/IMWRITE_ flags only (image/image_codec.h decodes and encodes)
#include <opencv2/imgproc.hpp>

#include "common.h"
#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/output_set.h"
#include "flexvi/core/text.h"
#include "flexvi/image/image_codec.h"
#include "flexvi/io/camera_yaml.h"
#include "flexvi/calib/remap.h"

namespace flexvi::app {

namespace {

struct UndistortArgs {
  std::string camera;
  std::string images;
  std::string out_dir;
  double alpha = 0.0;
};

std::string SizeText(int width, int height) { return std::to_string(width) + "x" + std::to_string(height); }

void Run(const UndistortArgs& a) {
  OutputSet outputs;  // every image or none; the folder appears at the end
  outputs.AddFolder(a.out_dir);
  const Camera camera = ReadOpenCVCamera(a.camera);
  const auto files = ExpandImageSet(a.images);
  // The maps are the camera's size, which its file states (up to 100000 x 100000): they
  // are built only once an image of that size was decoded (image sizes are bounded).
  UndistortMaps maps;
  cv::Mat map1, map2;
  for (size_t i = 0; i < files.size(); ++i) {
    const cv::Mat image = ReadImage(files[i], cv::IMREAD_UNCHANGED);
    // As detect refuses them: a PNG cannot hold these samples (floats of 0..1 became a
    // black 8-bit image), and flexvi does not guess their scale.
    Require(image.depth() == CV_8U || image.depth() == CV_16U,
            "image " + Quote(files[i]) +
                " holds samples of more than 16 bits (floating-point, 32-bit), which "
                "flexvi does not undistort; save it as an 8- or 16-bit integer image");
    Require(image.cols == camera.width() && image.rows == camera.height(),
            "image " + Quote(files[i]) + " is " + SizeText(image.cols, image.rows) + " but camera file " +
                Quote(a.camera) + " is for " + SizeText(camera.width(), camera.height()) +
                " images: give the camera file of the camera that took them");
    if (map1.empty()) {
      maps = MakeUndistortMaps(camera, a.alpha);
      map1 = cv::Mat(camera.height(), camera.width(), CV_32F, maps.map_x.data());
      map2 = cv::Mat(camera.height(), camera.width(), CV_32F, maps.map_y.data());
    }
    cv::Mat out;
    cv::remap(image, out, map1, map2, cv::INTER_LINEAR);
    std::vector<uchar> png;
    EncodeImage(".png", out, &png);
    outputs.Write(a.out_dir + "/" + std::filesystem::path(files[i]).stem().string() + ".png",
                  std::string(png.begin(), png.end()));
    if (files.size() >= 20) Progress("undistorting", i + 1, files.size());
  }
  outputs.Commit();
  std::printf("undistorted %zu images into %s\n", files.size(), a.out_dir.c_str());
}

}  // namespace

void AddUndistort(CLI::App* app) {
  auto args = std::make_shared<UndistortArgs>();
  auto* cmd = app->add_subcommand("undistort", "remove lens distortion from images");
  cmd->add_option("--camera", args->camera, "OpenCV YAML camera file")->required();
  cmd->add_option("--images", args->images, "image set: glob, folder or list file")->required();
  cmd->add_option("--out-dir", args->out_dir, "folder for the undistorted PNGs")->required();
  cmd->add_option("--alpha", args->alpha, "0: only valid pixels, 1: keep every source pixel")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
