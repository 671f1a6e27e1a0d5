#include "flexvi/ops/remap_images.h"

#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>  // the IMREAD_ flags only (image/image_codec.h decodes and encodes)
#include <opencv2/imgproc.hpp>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/text.h"
#include "flexvi/image/image_codec.h"
#include "flexvi/io/camera_yaml.h"
#include "flexvi/io/stereo_yaml.h"

namespace flexvi::ops {

namespace {

std::string SizeText(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

std::string Png(const cv::Mat& image) {
  std::vector<uchar> png;
  EncodeImage(".png", image, &png);
  return std::string(png.begin(), png.end());
}

std::string Stem(const std::string& file) {
  return std::filesystem::path(file).stem().string();
}

// A map as the cv::Mat cv::remap reads (no copy).
cv::Mat MapMat(const PixelMap& m) {
  return cv::Mat(static_cast<int>(m.rows()), static_cast<int>(m.cols()), CV_32F,
                 const_cast<float*>(m.data()));
}

}  // namespace

void RemapImage(const PixelMap& map_x, const PixelMap& map_y, const cv::Mat& image,
                cv::Mat* out) {
  cv::remap(image, *out, MapMat(map_x), MapMat(map_y), cv::INTER_LINEAR);
}

UndistortResult Run(const UndistortRequest& request, const Camera& camera,
                    const std::string& camera_name, const ImageSink& sink,
                    const ProgressFn& progress) {
  request.Check();
  const auto files = ExpandImageSet(request.images);
  UndistortResult r;
  for (size_t i = 0; i < files.size(); ++i) {
    const cv::Mat image = ReadImage(files[i], cv::IMREAD_UNCHANGED);
    // As detect refuses them: a PNG cannot hold these samples (floats of 0..1 became a
    // black 8-bit image), and flexvi does not guess their scale.
    Require(image.depth() == CV_8U || image.depth() == CV_16U,
            "image " + Quote(files[i]) +
                " holds samples of more than 16 bits (floating-point, 32-bit), which flexvi does not undistort; save it "
                "as an 8- or 16-bit integer image");
    Require(image.cols == camera.width() && image.rows == camera.height(),
            "image " + Quote(files[i]) + " is " + SizeText(image.cols, image.rows) +
                " but " + camera_name + " is for " +
                SizeText(camera.width(), camera.height()) +
                " images: give the camera file of the camera that took them");
    if (r.maps.map_x.size() == 0) r.maps = MakeUndistortMaps(camera, request.alpha);
    cv::Mat out;
    RemapImage(r.maps.map_x, r.maps.map_y, image, &out);
    r.images.push_back(Stem(files[i]) + ".png");
    if (sink) sink(r.images.back(), Png(out));
    if (progress) progress("undistorting", i + 1, files.size());
  }
  return r;
}

UndistortResult Run(const UndistortRequest& request, const ImageSink& sink,
                    const ProgressFn& progress) {
  request.Check();
  return Run(request, ReadOpenCVCamera(request.camera),
             "camera file " + Quote(request.camera), sink, progress);
}

RectifyResult Run(const RectifyRequest& request, const StereoRig& rig,
                  const std::string& stereo_name, const ImageSink& sink,
                  const ProgressFn& progress) {
  request.Check();
  const int width = rig.left.width(), height = rig.left.height();
  Require(rig.right.width() == width && rig.right.height() == height,
          stereo_name + " gives the left camera " + SizeText(width, height) +
              " images and the right one " +
              SizeText(rig.right.width(), rig.right.height()) +
              ": rectify needs one image size");
  RectifyResult r;
  std::vector<std::pair<std::string, std::string>> files;
  if (request.images.HasImages()) files = request.images.Pairs(&r.unmatched);
  // The maps are the size the stereo file states (up to 100000 x 100000): with images,
  // they are built only once the first pair was decoded at that size (image sizes are
  // bounded); without, MakeRectifyMaps refuses a size over the image limit.
  const auto make_maps = [&] {
    if (r.has_maps) return;
    r.maps = MakeRectifyMaps(rig, request.alpha);
    r.has_maps = true;
  };
  for (size_t i = 0; i < files.size(); ++i) {
    const cv::Mat l = ReadImage(files[i].first, cv::IMREAD_COLOR),
                  rr = ReadImage(files[i].second, cv::IMREAD_COLOR);
    for (const auto& [file, image] :
         {std::pair{files[i].first, l}, std::pair{files[i].second, rr}})
      Require(image.cols == width && image.rows == height,
              "image " + Quote(file) + " is " + SizeText(image.cols, image.rows) +
                  " but " + stereo_name + " is for " + SizeText(width, height) +
                  " images: give the stereo file of the rig that took them");
    make_maps();
    cv::Mat lr, rrr, both;
    RemapImage(r.maps.left_x, r.maps.left_y, l, &lr);
    RemapImage(r.maps.right_x, r.maps.right_y, rr, &rrr);
    cv::hconcat(lr, rrr, both);
    for (int k = 1; k <= request.lines; ++k) {
      const int y = k * height / (request.lines + 1);
      cv::line(both, {0, y}, {both.cols - 1, y}, cv::Scalar(0, 255, 0), 1, cv::LINE_AA);
    }
    r.images.push_back(Stem(files[i].first) + "_rectified.png");
    if (sink) sink(r.images.back(), Png(both));
    if (progress) progress("rectifying", i + 1, files.size());
  }
  if (request.maps) make_maps();
  return r;
}

std::string RectifyMapsFile(const RectifyMaps& maps) {
  cv::FileStorage fs(".yml.gz", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "left_map_x" << MapMat(maps.left_x) << "left_map_y" << MapMat(maps.left_y)
     << "right_map_x" << MapMat(maps.right_x) << "right_map_y" << MapMat(maps.right_y);
  return fs.releaseAndGetString();
}

RectifyResult Run(const RectifyRequest& request, const ImageSink& sink,
                  const ProgressFn& progress) {
  request.Check();
  return Run(request, ReadStereoRig(request.stereo),
             "stereo file " + Quote(request.stereo), sink, progress);
}

}  // namespace flexvi::ops
