// flexvi triangulate: 3D points (left camera frame) from pixel pairs in a CSV file
// (xl,yl,xr,yr per line), or of the target's points in one image pair.
#include <iostream>
#include <memory>
#include <sstream>

#include "common.h"
#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/io/point_csv.h"
#include "flexvi/io/stereo_yaml.h"

namespace flexvi::app {

namespace {

struct TriangulateArgs {
  std::string stereo;
  std::string points;
  StereoImageArgs images;
};

void Run(const TriangulateArgs& a) {
  std::string unit;
  const StereoRig rig = ReadStereoRig(a.stereo, &unit);
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> pairs;
  if (!a.points.empty()) {
    pairs = ParsePointPairsCsv(ReadFile(a.points, kPointFile), a.points);
  } else {
    const Pattern pattern = Pattern::Parse(a.images.detection.pattern);
    const DetectedPairs d = DetectStereoPairs(a.images, pattern);
    Require(!d.pairs.empty(), "the target was found in no image pair");
    for (const auto& p : d.pairs)
      for (size_t i = 0; i < p.left_points.size(); ++i) pairs.emplace_back(p.left_points[i], p.right_points[i]);
  }
  Require(!pairs.empty(), "no point pairs to triangulate");
  std::printf("x,y,z,epipolar_px  # left camera frame, %s\n", unit.c_str());
  for (const auto& [l, r] : pairs) {
    double epi = 0;
    const Eigen::Vector3d p = Triangulate(rig, l, r, &epi);
    std::printf("%.6f,%.6f,%.6f,%.4f\n", p.x(), p.y(), p.z(), epi);
  }
}

}  // namespace

void AddTriangulate(CLI::App* app) {
  auto args = std::make_shared<TriangulateArgs>();
  auto* cmd = app->add_subcommand("triangulate", "3D points from pixel pairs, with their epipolar error");
  cmd->add_option("--stereo", args->stereo, "stereo YAML")->required();
  cmd->add_option("--points", args->points, "CSV of xl,yl,xr,yr (pixels)");
  args->images.Add(cmd);
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
