// The input options several operations share: the target pattern and a stereo rig's
// image pairs (--left/--right or --pairs), defined once.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "flexvi/ops/option_spec.h"

namespace flexvi::ops {

inline constexpr const char* kPatternHelp =
    "kind:COLSxROWS:SPACING[unit], e.g. chessboard:9x7:20 (mm by default), "
    "charuco:11x8:20:15:DICT_5X5_100, "
    "aprilgrid:6x6:25mm:0.3";

// A stereo rig's images: left and right sets paired by the number in their file names, or
// a pairs list.
struct StereoImagesRequest {
  std::string left;   // left camera's images: glob, folder or list file
  std::string right;  // right camera's images
  std::string pairs;  // pairs list instead: one "left,right" line per pair

  template <class V>
  void VisitOptions(V& v) {
    v(Opt("left", "left camera's images: quoted glob, folder or list file"), left);
    v(Opt("right", "right camera's images"), right);
    v(Opt("pairs", "pairs list instead: one 'left,right' line per pair"), pairs);
  }
  bool HasImages() const { return !left.empty() || !right.empty() || !pairs.empty(); }
  // The pairs (pipeline/image_sets.h StereoImagePairs): images without a partner go to
  // `unmatched`. Throws flexvi::Error when there are none.
  std::vector<std::pair<std::string, std::string>> Pairs(
      std::vector<std::string>* unmatched) const;
};

}  // namespace flexvi::ops
