// flexvi triangulate / Python's triangulate: 3D points in the left camera's frame from
// pixel pairs (a CSV of xl,yl,xr,yr, arrays in Python) or from the target's points in
// image pairs, each with its right pixel's distance from its epipolar line.
#pragma once

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "flexvi/calib/stereo_geometry.h"
#include "flexvi/core/progress.h"
#include "flexvi/ops/detection.h"
#include "flexvi/ops/inputs.h"
#include "flexvi/target/pattern.h"

namespace flexvi::ops {

struct TriangulateRequest {
  std::string stereo;  // stereo YAML
  std::string points;  // CSV of xl,yl,xr,yr (pixels); or image pairs of the target
  StereoImagesRequest images;
  std::string pattern;  // with images
  DetectionRequest detection;

  template <class V>
  void VisitOptions(V& v) {
    v(Opt("stereo", "stereo YAML").Required(), stereo);
    v(Opt("points", "CSV of xl,yl,xr,yr (pixels); or image pairs of the target"), points);
    v.Group(images);
    v(Opt("pattern", std::string("with images: ") + kPatternHelp), pattern);
    v.Group(detection);
  }
  void Check() const { CheckOptions(*this); }
};

using PixelPair = std::pair<Eigen::Vector2d, Eigen::Vector2d>;  // (left, right) px

// The request's inputs, read (Python passes the rig and the pixel pairs in memory).
struct TriangulateInputs {
  StereoRig rig;
  std::string unit;               // the stereo file's
  std::vector<PixelPair> pixels;  // given pairs
  // Or image pairs of `pattern`, whose points both cameras saw are triangulated.
  std::vector<std::pair<std::string, std::string>> image_pairs;
  Pattern pattern;
};
// Throws flexvi::Error unless the request gives either a points file or image pairs (with
// a pattern).
TriangulateInputs ReadInputs(const TriangulateRequest& request);

struct TriangulateResult {
  std::vector<Eigen::Vector3d> points;  // left camera frame, `unit`
  std::vector<double> epipolar_px;  // each right pixel's distance from its epipolar line
  std::string unit;
};

// Every point or none: throws flexvi::Error naming the first pair whose rays do not meet
// in front of the cameras (parallel rays: a point at infinity), and when there is no
// pair.
TriangulateResult Run(const TriangulateRequest& request, const TriangulateInputs& inputs,
                      const ProgressFn& progress = nullptr);
TriangulateResult Run(const TriangulateRequest& request,
                      const ProgressFn& progress = nullptr);

// The CSV the command line prints: a header row x_UNIT,y_UNIT,z_UNIT,epipolar_px (names
// that csv, numpy's genfromtxt and pandas read as they are), then one row a point.
std::string ToCsv(const TriangulateResult& result);

}  // namespace flexvi::ops
