// flexvi check stereo / Python's check_stereo: the rig's accuracy from the target's own
// geometry, every triangulated neighbour distance against the nominal spacing
// (CheckNeighbourDistances, docs/conventions.md).
#pragma once

#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "flexvi/calib/stereo_geometry.h"
#include "flexvi/core/progress.h"
#include "flexvi/ops/detection.h"
#include "flexvi/ops/inputs.h"
#include "flexvi/target/pattern.h"

namespace flexvi::ops {

struct CheckStereoRequest {
  std::string stereo;  // stereo YAML (calibrate stereo's)
  StereoImagesRequest images;
  std::string pattern;
  double max_pair_rms =
      1.0;  // px: pairs one rigid board pose fits worse are skipped (not simultaneous)
  DetectionRequest detection;

  template <class V>
  void VisitOptions(V& v) {
    v(Opt("stereo", "stereo YAML").Required(), stereo);
    v.Group(images);
    v(Opt("pattern", kPatternHelp).Required(), pattern);
    v(Opt("max_pair_rms", "skip pairs one board pose cannot fit this well")
          .Unit("px")
          .Range(0, std::numeric_limits<double>::infinity()),
      max_pair_rms);
    v.Group(detection);
  }
  void Check() const { CheckOptions(*this); }
};

// The request's inputs, read (Python passes them in memory).
struct CheckStereoInputs {
  StereoRig rig;
  std::string rig_unit;  // the stereo file's unit; empty: unknown (a rig made in Python),
                         // not checked
  Pattern pattern;
  std::vector<std::pair<std::string, std::string>> pairs;  // (left, right) image files
};
CheckStereoInputs ReadInputs(const CheckStereoRequest& request);

struct CheckStereoResult {
  DistanceCheck check;  // pairs_checked > 0
  double nominal = 0;   // the pattern's spacing
  std::string unit;
};

// Throws flexvi::Error when the rig's unit is not the pattern's, or no pair is consistent
// with the rig.
CheckStereoResult Run(const CheckStereoRequest& request, const CheckStereoInputs& inputs,
                      const ProgressFn& progress = nullptr);
CheckStereoResult Run(const CheckStereoRequest& request,
                      const ProgressFn& progress = nullptr);

}  // namespace flexvi::ops
