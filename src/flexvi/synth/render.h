// Synthetic ground truth: images of a calibration target rendered through a known camera
// (with its lens distortion) from known poses, with blur and noise, so that accuracy is
// measured against the truth rather than against another program.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "flexvi/core/output_set.h"
#include "flexvi/camera/camera.h"
#include "flexvi/geometry/rigid3.h"
#include "flexvi/target/pattern.h"

namespace flexvi {

struct PoseSamplingOptions {
  double min_distance = 450.0;  // target centre's distance from the camera, target unit
  double max_distance = 900.0;
  double max_tilt_deg = 40.0;   // tilt of the target about its x and y axes
  double max_roll_deg = 25.0;   // turn about the optical axis (kept below 45: see conventions)
  double margin_px = 15.0;      // every point at least this far inside the image
  // 1: the whole target in view. Below 1 (boards with ids, ChArUco): views cut by the image
  // border, the target's centre anywhere in the image and at least this fraction of its
  // points `margin_px` inside.
  double min_visible_fraction = 1.0;
  void Check() const;
};

// The largest synthetic image, in pixels (rendering takes about 40 bytes a pixel).
constexpr double kMaxRenderPixels = 50e6;

// Throws flexvi::Error for a camera synthetic images cannot be rendered through: images
// outside 32x32 .. kMaxRenderPixels, focal lengths under a pixel.
void RequireRenderableCamera(const Camera& camera);

// `count` poses T_camera_target with the target in view (see min_visible_fraction),
// deterministic for `seed`.
std::vector<Rigid3> RandomTargetPoses(const Camera& camera, const Pattern& pattern, int count,
                                      uint64_t seed, const PoseSamplingOptions& options = {});

// Renders a target seen through a camera. The distortion map is computed once per
// renderer, so rendering many poses is cheap.
class TargetRenderer {
 public:
  TargetRenderer(const Camera& camera, const Pattern& pattern);
  // 8-bit greyscale image. blur_sigma_px: Gaussian blur (pixels); noise_sigma: Gaussian
  // noise in grey levels; seed makes the noise deterministic.
  cv::Mat Render(const Rigid3& T_camera_target, double blur_sigma_px, double noise_sigma,
                 uint64_t seed) const;
  // Where the target's points project (the truth a detector should find).
  std::vector<Eigen::Vector2d> TruePoints(const Rigid3& T_camera_target) const;

 private:
  Camera camera_;
  Pattern pattern_;
  cv::Mat texture_;            // the target's face, kPixelsPerSpacing pixels a spacing
  double pixels_per_unit_;
  cv::Mat ideal_x_, ideal_y_;  // distorted pixel -> undistorted (ideal pinhole) pixel
};

struct SynthSetOptions {
  int num_views = 24;
  double blur_sigma_px = 0.7;
  double noise_sigma = 2.0;
  uint64_t seed = 1;
  PoseSamplingOptions poses;
};

// Renders a set into `folder` (img_000.png, ...) and writes ground_truth.json beside it
// (camera, pattern, unit, every T_camera_target and the true image points).
void WriteSyntheticCameraSet(const std::string& folder, const Camera& camera,
                             const Pattern& pattern, const SynthSetOptions& options);
// The same, staged in `outputs` (folder is, or is inside, a folder declared there).
void WriteSyntheticCameraSet(OutputSet* outputs, const std::string& folder, const Camera& camera,
                             const Pattern& pattern, const SynthSetOptions& options);

// A camera like the real rig's (1360 x 1024, f about 2600 px, moderate distortion).
Camera ExampleCamera();

}  // namespace flexvi
