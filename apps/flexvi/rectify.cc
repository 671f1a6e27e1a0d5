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
#include "flexvi/image/image_codec.h"
#include "flexvi/io/stereo_yaml.h"
#include "flexvi/pipeline/remap.h"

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

void Run(const RectifyArgs& a) {
  OutputSet outputs;  // every pair or none; the folder appears at the end
  outputs.AddFolder(a.out_dir);
  const StereoRig rig = ReadStereoRig(a.stereo);
  RectifyMaps maps = MakeRectifyMaps(rig, a.alpha);
  const cv::Size size(rig.left.width(), rig.left.height());
  const cv::Mat lx(size, CV_32F, maps.left_x.data()), ly(size, CV_32F, maps.left_y.data());
  const cv::Mat rx(size, CV_32F, maps.right_x.data()), ry(size, CV_32F, maps.right_y.data());
  if (a.maps) {
    cv::FileStorage fs(".yml.gz", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
    fs << "left_map_x" << lx << "left_map_y" << ly << "right_map_x" << rx << "right_map_y" << ry;
    outputs.Write(a.out_dir + "/rectify_maps.yml.gz", fs.releaseAndGetString());
  }
  std::vector<std::pair<std::string, std::string>> files;
  std::vector<std::string> unmatched;
  if (!a.images.left.empty() || !a.images.right.empty() || !a.images.pairs_file.empty())
    files = ListStereoPairs(a.images, &unmatched);
  for (const auto& f : unmatched) Info("no partner for " + f);
  for (size_t i = 0; i < files.size(); ++i) {
    const cv::Mat l = ReadImage(files[i].first, cv::IMREAD_COLOR), r = ReadImage(files[i].second, cv::IMREAD_COLOR);
    Require(l.size() == size && r.size() == size, "images of '" + files[i].first + "' are not the rig's size");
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
