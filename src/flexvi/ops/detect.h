// flexvi detect / Python's detect: the target's points in every image of a set.
#pragma once

#include <string>
#include <vector>

#include "flexvi/core/progress.h"
#include "flexvi/ops/detection.h"
#include "flexvi/ops/inputs.h"
#include "flexvi/target/detect.h"
#include "flexvi/target/pattern.h"

namespace flexvi::ops {

struct DetectRequest {
  std::string images;  // image set: glob, folder or list file
  std::string pattern;
  DetectionRequest detection;

  template <class V>
  void VisitOptions(V& v) {
    v(Opt("images", "image set: a quoted glob, a folder or a list file (.txt)")
          .Required(),
      images);
    v(Opt("pattern", kPatternHelp).Required(), pattern);
    v.Group(detection);
  }
  void Check() const { CheckOptions(*this); }
};

struct DetectResult {
  Pattern pattern;
  std::vector<Detection>
      detections;  // every image, in file order (found or with the reason)
  size_t found = 0;
};

// Throws flexvi::Error when no image shows the target (DetectImages). `files` are the
// images given (Python's list); the other form expands `request.images`.
DetectResult Run(const DetectRequest& request, const Pattern& pattern,
                 const std::vector<std::string>& files,
                 const ProgressFn& progress = nullptr);
DetectResult Run(const DetectRequest& request, const ProgressFn& progress = nullptr);

// The detections file (`flexvi detect` -o or stdout; target/detect.h DetectionsToJson).
std::string ToJsonText(const DetectResult& result);

}  // namespace flexvi::ops
