// From image files to the observations the solvers take: detection of an image set,
// stereo pairs (by file number or a pairs list) with their checks, the starting cameras of
// a stereo solve, and the check that a camera file fits the images. The command line and
// the Python module call these; the library prints nothing, and what a caller may want
// to show comes back in the results (`notes`).
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "flexvi/calib/mono_calibration.h"
#include "flexvi/calib/stereo_calibration.h"
#include "flexvi/core/progress.h"
#include "flexvi/target/detect.h"

namespace flexvi {

// Detects `pattern` in every file (DetectImageSet, in parallel, cached). Throws
// flexvi::Error when the pattern is found in none of them.
std::vector<Detection> DetectImages(const std::vector<std::string>& files, const Pattern& pattern,
                                    const DetectorOptions& options, const ProgressFn& progress = nullptr);

// The image pairs of a stereo rig: from `pairs_file` (a pairs list, one "left,right" line a
// pair, every file checked to exist) when it is not empty, else the left and right image
// sets (ExpandImageSet specifications) paired by the number in their file names, with the
// images without a partner in `unmatched`. Throws flexvi::Error when there are no pairs.
std::vector<std::pair<std::string, std::string>> StereoImagePairs(const std::string& left, const std::string& right,
                                                                  const std::string& pairs_file,
                                                                  std::vector<std::string>* unmatched);

struct StereoDetections {
  std::vector<StereoPairObservations> pairs;  // the target found in both images
  std::vector<std::string> unmatched;         // images with no partner (filled by the caller)
  std::vector<std::pair<std::string, std::string>> not_found;  // (file, reason)
  int width = 0, height = 0;
};

// Detects both images of every pair. Throws flexvi::Error for one file used twice (or
// two with one content), left and right images of different sizes, and a pair whose two
// images show the target at the same pixels (one image twice).
StereoDetections DetectStereoPairs(const std::vector<std::pair<std::string, std::string>>& files,
                                   const Pattern& pattern, const DetectorOptions& options,
                                   const ProgressFn& progress = nullptr);

// One camera's views of the pairs.
std::vector<ViewObservations> StereoSide(const std::vector<StereoPairObservations>& pairs, bool left);

// Starting cameras for CalibrateStereo: each camera calibrated alone on its views of the
// pairs with `mono` less board bow, corner rejection and std devs (the joint solve does
// those). Then each pair's relative pose of the cameras, from each camera's own board
// pose: for images taken at one moment they agree; pairs mismatched (file numbers shifted
// by one) scatter. Throws flexvi::Error when fewer than half the pairs agree.
struct StereoStartingCameras {
  Camera left, right;
  size_t pairs_agreeing = 0;  // within 25% of the median relative translation
  size_t pairs_compared = 0;
};
StereoStartingCameras StartingCamerasForStereo(const std::vector<StereoPairObservations>& pairs, int width,
                                               int height, const MonoCalibrationOptions& mono);

// Throws flexvi::Error unless `camera` (read from `camera_file`) has the images' size.
void RequireCameraFitsImages(const Camera& camera, int width, int height, const std::string& camera_file);

}  // namespace flexvi
