// Detection speed, phase by phase, against the JPEG decode time (issue 13).
//
//   build/bin/detect_bench [--images GLOB] [--first 96] [--repeat 3]
//
// For each image (file bytes in memory, one thread): the decode alone (flexvi's
// DecodeImage with its checks of the file, and its JPEG decoder alone against cv::imdecode
// on the same bytes, IMREAD_GRAYSCALE), then DetectInImage with the default refinement and with
// --opencv-corners' settings. Then DetectImageSet (read + decode + detect, no cache) on
// 1 and 2 threads. Times are wall milliseconds, the median over `repeat` passes.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "flexvi/core/files.h"
#include "flexvi/image/image_codec.h"
#include "flexvi/target/detect.h"

namespace {

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  std::string images = "../shared/data/stereo-chessboard-9x7/cam1_*.jpg";
  size_t first = 96;
  int repeat = 3;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--images")) images = argv[i + 1];
    else if (!std::strcmp(argv[i], "--first")) first = std::stoul(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--repeat")) repeat = std::stoi(argv[i + 1]);
  }
  try {
    auto files = flexvi::ExpandImageSet(images);
    if (files.size() > first) files.resize(first);
    std::vector<std::string> bytes;
    for (const auto& f : files) bytes.push_back(flexvi::ReadFile(f));
    const flexvi::Pattern pattern = flexvi::Pattern::Parse("chessboard:9x7:20");
    flexvi::DetectorOptions defaults;
    flexvi::DetectorOptions opencv_corners;
    opencv_corners.symmetric_refinement = false;
    opencv_corners.subpix_blur_sigma_px = 0;
    std::vector<double> decode, direct_grey, detect_default, detect_opencv, opencv_grey;
    int found = 0;
    for (int r = 0; r < repeat; ++r) {
      double t_decode = 0, t_direct = 0, t_default = 0, t_opencv = 0, t_opencv_grey = 0;
      found = 0;
      for (size_t i = 0; i < files.size(); ++i) {
        double t = Now();
        const cv::Mat grey = flexvi::DecodeImage(files[i], bytes[i], cv::IMREAD_GRAYSCALE);
        t_decode += Now() - t;
        const cv::Mat bytes_mat(1, static_cast<int>(bytes[i].size()), CV_8U, const_cast<char*>(bytes[i].data()));
        t = Now();
        cv::Mat direct;
        flexvi::DecodeJpegDirectly(bytes[i], cv::IMREAD_GRAYSCALE, &direct);
        t_direct += Now() - t;
        t = Now();
        const cv::Mat opencv = cv::imdecode(bytes_mat, cv::IMREAD_GRAYSCALE);
        t_opencv_grey += Now() - t;
        if (cv::norm(opencv, grey, cv::NORM_INF) != 0) std::fprintf(stderr, "detect_bench: %s decodes differently\n", files[i].c_str());
        t = Now();
        found += flexvi::DetectInImage(grey, pattern, defaults).found;
        t_default += Now() - t;
        t = Now();
        flexvi::DetectInImage(grey, pattern, opencv_corners);
        t_opencv += Now() - t;
      }
      decode.push_back(1e3 * t_decode / files.size());
      direct_grey.push_back(1e3 * t_direct / files.size());
      opencv_grey.push_back(1e3 * t_opencv_grey / files.size());

      detect_default.push_back(1e3 * t_default / files.size());
      detect_opencv.push_back(1e3 * t_opencv / files.size());
    }
    std::printf("%zu images (%s), target found in %d; one thread, ms per image (median of %d):\n", files.size(),
                images.c_str(), found, repeat);
    std::printf("  decode (flexvi DecodeImage, grey) %7.2f  (with its checks of the file)\n", Median(decode));
    std::printf("  decode (DecodeJpegDirectly, grey) %7.2f\n", Median(direct_grey));
    std::printf("  decode (cv::imdecode, grey)       %7.2f\n", Median(opencv_grey));
    std::printf("  detect, default refinement        %7.2f  (%.2fx the decode)\n", Median(detect_default),
                Median(detect_default) / Median(decode));
    std::printf("  detect, --opencv-corners          %7.2f\n", Median(detect_opencv));
    std::printf("  decode + detect (default)         %7.2f  (%.2fx the decode)\n",
                Median(decode) + Median(detect_default), (Median(decode) + Median(detect_default)) / Median(decode));
    for (int threads : {1, 2}) {
      std::vector<double> wall;
      for (int r = 0; r < repeat; ++r) {
        flexvi::DetectorOptions o = defaults;
        o.cache_dir = "";
        o.threads = threads;
        const double t = Now();
        flexvi::DetectImageSet(files, pattern, o);
        wall.push_back(Now() - t);
      }
      std::printf("DetectImageSet, %d thread(s), no cache: %.3f s wall, %.2f ms per image per core\n", threads,
                  Median(wall), 1e3 * Median(wall) * threads / files.size());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "detect_bench: error: %s\n", e.what());
    return 2;
  }
  return 0;
}
