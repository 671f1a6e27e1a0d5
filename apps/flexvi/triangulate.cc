// flexvi triangulate: 3D points (left camera frame) from pixel pairs in a CSV file
// (xl,yl,xr,yr per line), or of the target's points in image pairs; a CSV on stdout
// (x_UNIT,y_UNIT,z_UNIT,epipolar_px).
#include <cctype>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

#include "common.h"
#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/text.h"
#include "flexvi/io/point_csv.h"
#include "flexvi/io/stereo_yaml.h"

namespace flexvi::app {

namespace {

struct TriangulateArgs {
  std::string stereo;
  std::string points;
  StereoImageArgs images;
};

// The CSV's names carry the units: a plain header row that csv, numpy's genfromtxt
// (names=True) and pandas read as is (a comment line before it would be read as the names).
std::string CsvHeader(const std::string& unit) {
  std::string u = unit;
  for (char& c : u)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return "x_" + u + ",y_" + u + ",z_" + u + ",epipolar_px";
}

std::string PixelText(const Eigen::Vector2d& p) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.6g,%.6g", p.x(), p.y());
  return buf;
}

void Run(const TriangulateArgs& a) {
  Require(a.points.empty() == a.images.HasImages(),
          a.points.empty() ? "give --points FILE (a CSV of xl,yl,xr,yr pixels) or image pairs (--left and --right, or "
                             "--pairs) with --pattern"
                           : "give either --points or image pairs (--left/--right/--pairs), not both");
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
  // Every point first, printed together: an error on one leaves stdout and stderr clean.
  // A pair without a finite depth in front of both cameras (zero or negative disparity)
  // has no point to print: refused, naming the first such pair and how many there are.
  std::string csv = CsvHeader(unit) + "\n";
  char line[160];
  size_t without_depth = 0, first_without = 0;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const auto& [l, r] = pairs[i];
    double epi = 0;
    const Eigen::Vector3d p = Triangulate(rig, l, r, &epi);
    if (!AtFiniteDepthInFront(rig, l, r, p) || !std::isfinite(epi)) {
      if (without_depth++ == 0) first_without = i;
      continue;
    }
    std::snprintf(line, sizeof(line), "%.6f,%.6f,%.6f,%.4f\n", p.x(), p.y(), p.z(), epi);
    csv += line;
  }
  if (without_depth > 0) {
    const auto& [l, r] = pairs[first_without];
    const std::string others =
        without_depth > 1 ? " (and " + std::to_string(without_depth - 1) +
                                " more of the " + std::to_string(pairs.size()) + " pairs)"
                          : "";
    throw Error("point pair " + std::to_string(first_without + 1) + " " +
                Quote(PixelText(l) + " / " + PixelText(r)) + others +
                " has no finite depth in front of both cameras (its rays are parallel or "
                "meet behind them: zero or "
                "negative disparity): check the point pairs and the stereo file, or "
                "leave such pairs out");
  }
  Info("points in the left camera's frame (" + unit + "); epipolar_px: the right pixel's distance from its "
       "epipolar line");
  std::fputs(csv.c_str(), stdout);
}

}  // namespace

void AddTriangulate(CLI::App* app) {
  auto args = std::make_shared<TriangulateArgs>();
  auto* cmd = app->add_subcommand("triangulate", "3D points from pixel pairs, with their epipolar error");
  cmd->add_option("--stereo", args->stereo, "stereo YAML")->required();
  cmd->add_option("--points", args->points, "CSV of xl,yl,xr,yr (pixels); or image pairs of the target");
  args->images.Add(cmd, false);
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
