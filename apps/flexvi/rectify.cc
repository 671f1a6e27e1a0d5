// flexvi rectify: rectified image pairs side by side with horizontal guide lines (a
// visual check that rows correspond), and optionally the rectification maps for video.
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
#include "flexvi/io/stereo_yaml.h"
#include "flexvi/calib/remap.h"

namespace flexvi::app {

namespace {

struct RectifyArgs {
  std::string stereo;
  StereoImageArgs images;
  std::string out_dir;
  int lines = 24;
  double alpha = 0.0;
  bool maps = false;
};

std::string SizeText(const cv::Size& s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

void Run(const RectifyArgs& a) {
  OutputSet outputs;  // every pair or none; the folder appears at the end
  outputs.AddFolder(a.out_dir);
  const StereoRig rig = ReadStereoRig(a.stereo);
  const cv::Size size(rig.left.width(), rig.left.height());
  Require(rig.right.width() == size.width && rig.right.height() == size.height,
          "stereo file " + Quote(a.stereo) + " gives the left camera " + SizeText(size) + " images and the right one " +
              SizeText(cv::Size(rig.right.width(), rig.right.height())) + ": rectify needs one image size");
  std::vector<std::pair<std::string, std::string>> files;
  std::vector<std::string> unmatched;
  if (!a.images.left.empty() || !a.images.right.empty() || !a.images.pairs_file.empty())
    files = ListStereoPairs(a.images, &unmatched);
  for (const auto& f : unmatched) Info("no partner for " + f);
  // The maps are the size the stereo file states (up to 100000 x 100000): with images,
  // they are built only once the first pair was decoded at that size (image sizes are
  // bounded); without, MakeRectifyMaps refuses a size over the image limit.
  RectifyMaps maps;
  cv::Mat lx, ly, rx, ry;
  const auto make_maps = [&] {
    maps = MakeRectifyMaps(rig, a.alpha);
    lx = cv::Mat(size, CV_32F, maps.left_x.data()), ly = cv::Mat(size, CV_32F, maps.left_y.data());
    rx = cv::Mat(size, CV_32F, maps.right_x.data()), ry = cv::Mat(size, CV_32F, maps.right_y.data());
  };
  for (size_t i = 0; i < files.size(); ++i) {
    const cv::Mat l = ReadImage(files[i].first, cv::IMREAD_COLOR), r = ReadImage(files[i].second, cv::IMREAD_COLOR);
    for (const auto& [file, image] : {std::pair{files[i].first, l}, std::pair{files[i].second, r}})
      Require(image.size() == size, "image " + Quote(file) + " is " + SizeText(image.size()) + " but stereo file " +
                                        Quote(a.stereo) + " is for " + SizeText(size) +
                                        " images: give the stereo file of the rig that took them");
    if (lx.empty()) make_maps();
    cv::Mat lr, rr, both;
    cv::remap(l, lr, lx, ly, cv::INTER_LINEAR);
    cv::remap(r, rr, rx, ry, cv::INTER_LINEAR);
    cv::hconcat(lr, rr, both);
    for (int k = 1; k <= a.lines; ++k) {
      const int y = k * size.height / (a.lines + 1);
      cv::line(both, {0, y}, {both.cols - 1, y}, cv::Scalar(0, 255, 0), 1, cv::LINE_AA);
    }
    std::vector<uchar> png;
    EncodeImage(".png", both, &png);
    outputs.Write(a.out_dir + "/" + std::filesystem::path(files[i].first).stem().string() + "_rectified.png",
                  std::string(png.begin(), png.end()));
    if (files.size() >= 20) Progress("rectifying", i + 1, files.size());
  }
  if (a.maps) {
    if (lx.empty()) make_maps();
    cv::FileStorage fs(".yml.gz", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
    fs << "left_map_x" << lx << "left_map_y" << ly << "right_map_x" << rx << "right_map_y" << ry;
    outputs.Write(a.out_dir + "/rectify_maps.yml.gz", fs.releaseAndGetString());
  }
  outputs.Commit();
  std::printf("rectified %zu pairs into %s%s\n", files.size(), a.out_dir.c_str(), a.maps ? " (with rectify_maps.yml.gz)" : "");
}

}  // namespace

void AddRectify(CLI::App* app) {
  auto args = std::make_shared<RectifyArgs>();
  auto* cmd = app->add_subcommand("rectify", "rectified image pairs with guide lines, and rectification maps");
  cmd->add_option("--stereo", args->stereo, "stereo YAML from 'flexvi calibrate stereo'")->required();
  cmd->add_option("--left", args->images.left, "left images");
  cmd->add_option("--right", args->images.right, "right images");
  cmd->add_option("--pairs", args->images.pairs_file, "pairs list instead: one 'left,right' line per pair");
  cmd->add_option("--out-dir", args->out_dir, "output folder")->required();
  cmd->add_option("--lines", args->lines, "horizontal guide lines")->check(CLI::Range(0, 500))->capture_default_str();
  cmd->add_option("--alpha", args->alpha, "0: valid pixels only, 1: all source pixels")->check(CLI::Range(0.0, 1.0))->capture_default_str();
  cmd->add_flag("--maps", args->maps, "write the undistort-rectify maps (rectify_maps.yml.gz)");
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
