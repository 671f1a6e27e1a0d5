#include "flexvi/ops/triangulate.h"

#include <cctype>
#include <cmath>
#include <cstdio>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/text.h"
#include "flexvi/io/point_csv.h"
#include "flexvi/io/stereo_yaml.h"
#include "flexvi/pipeline/image_sets.h"

namespace flexvi::ops {

namespace {

std::string PixelText(const Eigen::Vector2d& p) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.6g,%.6g", p.x(), p.y());
  return buf;
}

}  // namespace

TriangulateInputs ReadInputs(const TriangulateRequest& request) {
  request.Check();
  Require(
      request.points.empty() == request.images.HasImages(),
      request.points.empty()
          ? "give --points FILE (a CSV of xl,yl,xr,yr pixels) or image pairs (--left and "
            "--right, or --pairs) with --pattern"
          : "give either --points or image pairs (--left/--right/--pairs), not both");
  TriangulateInputs in;
  in.rig = ReadStereoRig(request.stereo, &in.unit);
  if (!request.points.empty()) {
    in.pixels = ParsePointPairsCsv(ReadFile(request.points, kPointFile), request.points);
  } else {
    Require(!request.pattern.empty(),
            "give --pattern with image pairs: the target whose points are triangulated");
    in.pattern = Pattern::Parse(request.pattern);
    std::vector<std::string> unmatched;
    in.image_pairs = request.images.Pairs(&unmatched);
  }
  return in;
}

TriangulateResult Run(const TriangulateRequest& request, const TriangulateInputs& in,
                      const ProgressFn& progress) {
  request.Check();
  std::vector<PixelPair> pairs = in.pixels;
  if (!in.image_pairs.empty()) {
    const StereoDetections d = DetectStereoPairs(
        in.image_pairs, in.pattern, request.detection.ToDetectorOptions(), progress);
    Require(!d.pairs.empty(), "the target was found in no image pair");
    for (const auto& p : d.pairs)
      for (size_t i = 0; i < p.left_points.size(); ++i)
        pairs.emplace_back(p.left_points[i], p.right_points[i]);
  }
  Require(!pairs.empty(), "no point pairs to triangulate");
  TriangulateResult r;
  r.unit = in.unit;
  // A pair without a finite depth in front of both cameras (zero or negative disparity)
  // has no point to give: refused, naming the first such pair and how many there are.
  size_t without_depth = 0, first_without = 0;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const auto& [l, rp] = pairs[i];
    double epi = 0;
    const Eigen::Vector3d p = Triangulate(in.rig, l, rp, &epi);
    if (!AtFiniteDepthInFront(in.rig, l, rp, p) || !std::isfinite(epi)) {
      if (without_depth++ == 0) first_without = i;
      continue;
    }
    r.points.push_back(p);
    r.epipolar_px.push_back(epi);
  }
  if (without_depth > 0) {
    const auto& [l, rp] = pairs[first_without];
    const std::string others = without_depth > 1 ? " (and " + std::to_string(without_depth - 1) + " more of the " +
                                                       std::to_string(pairs.size()) + " pairs)"
                                                 : "";
    throw Error("point pair " + std::to_string(first_without + 1) + " " + Quote(PixelText(l) + " / " + PixelText(rp)) +
                others +
                " has no finite depth in front of both cameras (its rays are parallel or meet behind them: zero or "
                "negative disparity): check the point pairs and the stereo file, or leave such pairs out");
  }
  return r;
}

TriangulateResult Run(const TriangulateRequest& request, const ProgressFn& progress) {
  return Run(request, ReadInputs(request), progress);
}

std::string ToCsv(const TriangulateResult& r) {
  std::string u = r.unit;
  for (char& c : u)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  std::string csv = "x_" + u + ",y_" + u + ",z_" + u + ",epipolar_px\n";
  char line[160];
  for (size_t i = 0; i < r.points.size(); ++i) {
    const Eigen::Vector3d& p = r.points[i];
    std::snprintf(line, sizeof(line), "%.6f,%.6f,%.6f,%.4f\n", p.x(), p.y(), p.z(),
                  r.epipolar_px[i]);
    csv += line;
  }
  return csv;
}

}  // namespace flexvi::ops
