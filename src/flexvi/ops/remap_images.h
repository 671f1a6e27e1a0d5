// flexvi undistort and rectify / Python's undistort, undistort_maps and rectify: images
// through cv::remap's maps (calib/remap.h), and the PNGs the command line writes.
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "flexvi/calib/stereo_geometry.h"
#include "flexvi/camera/camera.h"
#include "flexvi/core/progress.h"
#include "flexvi/ops/inputs.h"
#include "flexvi/calib/remap.h"

namespace cv {
class Mat;
}

namespace flexvi::ops {

struct UndistortRequest {
  std::string camera;  // OpenCV YAML camera file
  std::string images;  // image set: glob, folder or list file
  double alpha = 0.0;  // 0: only valid pixels, 1: every source pixel

  template <class V>
  void VisitOptions(V& v) {
    v(Opt("camera", "OpenCV YAML camera file").Required(), camera);
    v(Opt("images", "image set: glob, folder or list file").Required(), images);
    v(Opt("alpha", "0: only valid pixels, 1: keep every source pixel").Range(0, 1),
      alpha);
  }
  void Check() const { CheckOptions(*this); }
};

// Takes each output image as it is made: its file name (no folder) and its PNG. The
// command line stages it in its OutputSet (on disk, committed at the end): a set of
// hundreds of images is never held in memory.
using ImageSink = std::function<void(const std::string& name, const std::string& png)>;

struct UndistortResult {
  UndistortMaps maps;  // empty when there was no image
  std::vector<std::string>
      images;  // <stem>.png of each input, in order (given to the sink)
};

// The maps are the camera's size, which its file states (up to 100000 x 100000): they are
// built only once an image of that size was decoded (image sizes are bounded). Throws
// flexvi::Error for an image of another size than the camera's (`camera_name` in the
// message: "camera file 'cam.yaml'").
UndistortResult Run(const UndistortRequest& request, const Camera& camera,
                    const std::string& camera_name, const ImageSink& sink,
                    const ProgressFn& progress = nullptr);
UndistortResult Run(const UndistortRequest& request, const ImageSink& sink,
                    const ProgressFn& progress = nullptr);

// `image` (any depth, 1 to 4 channels, the maps' size) through the maps, bilinear.
void RemapImage(const PixelMap& map_x, const PixelMap& map_y, const cv::Mat& image,
                cv::Mat* out);

struct RectifyRequest {
  std::string stereo;  // stereo YAML
  StereoImagesRequest images;
  int lines = 24;      // horizontal guide lines drawn across each rectified pair
  double alpha = 0.0;  // 0: valid pixels only, 1: all source pixels
  bool maps = false;   // the maps also without images (the command line writes
                       // rectify_maps.yml.gz)

  template <class V>
  void VisitOptions(V& v) {
    v(Opt("stereo", "stereo YAML from 'flexvi calibrate stereo'").Required(), stereo);
    v.Group(images);
    v(Opt("lines", "horizontal guide lines").Range(0, 500), lines);
    v(Opt("alpha", "0: valid pixels only, 1: all source pixels").Range(0, 1), alpha);
    v(Opt("maps", "write the undistort-rectify maps (rectify_maps.yml.gz)")
          .CommandLineOnly(),
      maps);
  }
  void Check() const { CheckOptions(*this); }
};

struct RectifyResult {
  RectifyMaps maps;  // made with the first pair, or with `maps`; else empty
  bool has_maps = false;
  // <left stem>_rectified.png (given to the sink): both images side by side, with the
  // guide lines
  std::vector<std::string> images;
  std::vector<std::string> unmatched;  // images without a partner
};

// Throws flexvi::Error when the rig's two cameras differ in image size or an image is not
// their size (`stereo_name` in the message: "stereo file 'stereo.yaml'").
RectifyResult Run(const RectifyRequest& request, const StereoRig& rig,
                  const std::string& stereo_name, const ImageSink& sink,
                  const ProgressFn& progress = nullptr);
RectifyResult Run(const RectifyRequest& request, const ImageSink& sink,
                  const ProgressFn& progress = nullptr);

// rectify_maps.yml.gz: the four maps (left_map_x, left_map_y, right_map_x, right_map_y)
// in OpenCV's gzipped YAML, as cv::FileStorage reads them.
std::string RectifyMapsFile(const RectifyMaps& maps);

}  // namespace flexvi::ops
