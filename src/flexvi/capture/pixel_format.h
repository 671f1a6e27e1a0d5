// Camera pixel formats (GenICam Pixel Format Naming Convention names, as Aravis and the
// cameras state them) converted to the images the rest of flexvi reads: 8-bit greyscale
// (CV_8UC1) or 8-bit BGR (CV_8UC3, OpenCV's channel order).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

namespace flexvi {

// The formats ConvertFrame reads: Mono8, BayerRG8, BayerGR8, BayerGB8, BayerBG8, RGB8,
// BGR8 (also "RGB8Packed" and "BGR8Packed", their older names).
const std::vector<std::string>& SupportedPixelFormats();
bool IsSupportedPixelFormat(const std::string& name);

// A frame's pixels as an image: Mono8 -> CV_8UC1; Bayer*8 demosaiced (OpenCV's bilinear
// demosaicing) and RGB8/BGR8 -> CV_8UC3 BGR. `data` holds `size` bytes, rows packed
// without padding. Throws flexvi::Error for an unsupported format or too few bytes.
cv::Mat ConvertFrame(const uint8_t* data, size_t size, int width, int height, const std::string& pixel_format);

}  // namespace flexvi
