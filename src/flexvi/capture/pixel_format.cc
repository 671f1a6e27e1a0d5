#include "flexvi/capture/pixel_format.h"

#include <algorithm>

#include <opencv2/imgproc.hpp>

#include "flexvi/core/error.h"
#include "flexvi/core/text.h"

namespace flexvi {

namespace {

std::string Canonical(const std::string& name) {
  if (name == "RGB8Packed") return "RGB8";
  if (name == "BGR8Packed") return "BGR8";
  return name;
}

}  // namespace

const std::vector<std::string>& SupportedPixelFormats() {
  static const std::vector<std::string> formats = {"Mono8",    "BayerRG8", "BayerGR8", "BayerGB8",
                                                   "BayerBG8", "RGB8",     "BGR8"};
  return formats;
}

bool IsSupportedPixelFormat(const std::string& name) {
  const auto& f = SupportedPixelFormats();
  return std::find(f.begin(), f.end(), Canonical(name)) != f.end();
}

cv::Mat ConvertFrame(const uint8_t* data, size_t size, int width, int height, const std::string& pixel_format) {
  const std::string format = Canonical(pixel_format);
  Require(IsSupportedPixelFormat(format),
          "pixel format " + Quote(pixel_format) + " is not supported: set the camera to Mono8, a Bayer*8 format or RGB8");
  Require(width > 0 && height > 0, "the camera sent a frame of " + std::to_string(width) + "x" +
                                       std::to_string(height) + " pixels: check its Width and Height");
  const size_t channels = (format == "RGB8" || format == "BGR8") ? 3 : 1;
  const size_t needed = static_cast<size_t>(width) * static_cast<size_t>(height) * channels;
  Require(data != nullptr && size >= needed,
          "the camera sent " + std::to_string(size) + " bytes for a " + std::to_string(width) + "x" +
              std::to_string(height) + " " + format + " frame (" + std::to_string(needed) +
              " expected): a frame was cut short (lower the packet size or the frame rate)");
  // The source is not modified: the header only wraps it for OpenCV's conversions.
  uint8_t* pixels = const_cast<uint8_t*>(data);
  if (format == "Mono8") return cv::Mat(height, width, CV_8UC1, pixels).clone();
  cv::Mat out;
  if (format == "RGB8") {
    cv::cvtColor(cv::Mat(height, width, CV_8UC3, pixels), out, cv::COLOR_RGB2BGR);
    return out;
  }
  if (format == "BGR8") return cv::Mat(height, width, CV_8UC3, pixels).clone();
  // OpenCV names a Bayer layout by the second row's second and third pixels, GenICam by
  // the first row's first two: GenICam's RG (R at (0,0)) is OpenCV's BG.
  int code = 0;
  if (format == "BayerRG8") code = cv::COLOR_BayerBG2BGR;
  if (format == "BayerBG8") code = cv::COLOR_BayerRG2BGR;
  if (format == "BayerGR8") code = cv::COLOR_BayerGB2BGR;
  if (format == "BayerGB8") code = cv::COLOR_BayerGR2BGR;
  cv::cvtColor(cv::Mat(height, width, CV_8UC1, pixels), out, code);
  return out;
}

}  // namespace flexvi
