// Shared pieces of the flexvi subcommands: progress on stderr, detection of an image set
// with the standard options, and JSON views of results.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "flexvi/calib/image_set_checks.h"
#include "flexvi/calib/mono_calibration.h"
#include "flexvi/calib/stereo_calibration.h"
#include "flexvi/io/calibration_json.h"
#include "flexvi/io/json_values.h"
#include "flexvi/ops/detection.h"
#include "flexvi/pipeline/camera_pipeline.h"
#include "flexvi/pipeline/stereo_pipeline.h"
#include "flexvi/pipeline/image_sets.h"
#include "flexvi/target/detect.h"

namespace flexvi::app {

// Options every command that detects targets shares: the image set, the pattern and the
// detection options of ops::DetectionRequest (--detector, --opencv-corners, --min-corners,
// --cache, --no-cache, --threads), defined once for the command line, Python and the service.
struct DetectionArgs {
  std::string images;
  std::string pattern;  // required (--pattern), no default
  ops::DetectionRequest request;
  void Add(CLI::App* cmd, bool images_required = true);
  DetectorOptions Options() const { return request.ToDetectorOptions(); }
};

// Left and right image sets of a stereo rig, paired by the number in their file names
// or by a pairs list (one "left,right" line each).
struct StereoImageArgs {
  std::string left;
  std::string right;
  std::string pairs_file;
  DetectionArgs detection;  // pattern, detector, cache (its --images is unused)
  // Without `images_required` the images are optional, and --pattern is needed with them.
  void Add(CLI::App* cmd, bool images_required = true);
  bool HasImages() const { return !left.empty() || !right.empty() || !pairs_file.empty(); }
};

// The image pairs of `a` (pipeline/image_sets.h StereoImagePairs): its pairs list (every
// file must exist), else its left and right sets paired by file number (images without a
// partner go to `unmatched`). Never empty.
std::vector<std::pair<std::string, std::string>> ListStereoPairs(const StereoImageArgs& a,
                                                                 std::vector<std::string>* unmatched);

// The pairs of the arguments' images, detected (pipeline/image_sets.h), with progress.
using DetectedPairs = StereoDetections;
DetectedPairs DetectStereoPairs(const StereoImageArgs& args, const Pattern& pattern);

// Progress lines on stderr ("flexvi: detecting 40/120"), at most every 10%.
void Progress(const std::string& what, size_t done, size_t total);
// Progress of image detection: lines only for sets of 20 images or more.
void DetectionProgress(const std::string& what, size_t done, size_t total);
void Info(const std::string& line);

// Expands the image set and detects, with progress; throws flexvi::Error when no image
// shows the target.
std::vector<Detection> DetectAll(const DetectionArgs& args, const Pattern& pattern);

// The camera model's flags of calibrate camera and validate camera: --rational,
// --fix-principal-point, --fix-aspect-ratio, --zero-tangential, --fix-k3, --no-board-warp,
// --outlier-sigmas (--opencv-compatible is each command's own: its help differs).
void AddCameraModelFlags(CLI::App* cmd, CameraCalibrationChoices* choices);

// --std-dev-method, --bootstrap-samples, and --seed unless `seed` is null (docs/uncertainty.md).
void AddStdDevOptions(CLI::App* cmd, std::string* method, int* samples, uint64_t* seed);
// Each warning on stderr ("flexvi: warning: ...").
void PrintWarnings(const std::vector<std::string>& warnings);

// The metric depth step's cross-validation summary lines on stdout.
void PrintMetricCrossValidation(const MetricCrossValidation& cv, const std::string& unit);

// The corners' coverage of the image: one summary line on stdout.
void PrintCoverage(const ImageCoverage& c, const std::string& camera = "");

// The projection uncertainty maps ("projection_uncertainty" of a result JSON): one line a
// map on stdout (least and largest worst-direction std dev), or why there are none.
void PrintProjectionUncertainty(const nlohmann::json& u, const std::string& unit, const std::string& camera = "");

void AddCalibrateCamera(CLI::App* calibrate);
void AddDetect(CLI::App* app);
void AddUndistort(CLI::App* app);
void AddSynthCamera(CLI::App* synth);
void AddCalibrateHandEye(CLI::App* calibrate);
void AddCalibrateStereo(CLI::App* calibrate);
void AddRectify(CLI::App* app);
void AddTriangulate(CLI::App* app);
void AddCheckStereo(CLI::App* check);
void AddLocate(CLI::App* app);
void AddExperimentTrueIntrinsics(CLI::App* experiment);
void AddExperimentHandEyeOutliers(CLI::App* experiment);
void AddExperimentStereoRepeatability(CLI::App* experiment);
void AddSynthHandEye(CLI::App* synth);
void AddDemo(CLI::App* app);
void AddServe(CLI::App* app);
void AddClient(CLI::App* app);
void AddKeygen(CLI::App* app);
void AddBoard(CLI::App* app);
void AddReport(CLI::App* app);
void AddCompare(CLI::App* compare);
void AddCapture(CLI::App* app);
void AddValidate(CLI::App* app);
void AddOptions(CLI::App* app);

}  // namespace flexvi::app
