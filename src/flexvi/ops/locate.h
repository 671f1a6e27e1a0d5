// flexvi locate / Python's locate: the pose of a target fixed in the cell (a feeder, a
// fixture) from one image and the camera's intrinsics (calib/locate.h LocateTarget).
#pragma once

#include <string>
#include <vector>

#include "flexvi/camera/camera.h"
#include "flexvi/core/progress.h"
#include "flexvi/ops/detection.h"
#include "flexvi/ops/inputs.h"
#include "flexvi/calib/locate.h"
#include "flexvi/target/pattern.h"

namespace flexvi::ops {

struct LocateRequest {
  std::string camera;  // OpenCV YAML camera file
  std::string images;  // one image (a glob, folder or list file that gives one)
  std::string pattern;
  DetectionRequest detection;

  template <class V>
  void VisitOptions(V& v) {
    v(Opt("camera", "OpenCV YAML camera file").Required(), camera);
    v(Opt("images", "the image: a file, or a quoted glob, folder or list file giving one")
          .Required(),
      images);
    v(Opt("pattern", kPatternHelp).Required(), pattern);
    v.Group(detection);
  }
  void Check() const { CheckOptions(*this); }
};

// The request's inputs, read (Python passes them in memory).
struct LocateInputs {
  Camera camera;
  std::string camera_name;  // for messages: the camera file
  Pattern pattern;
  std::vector<std::string> images;  // exactly one
};
LocateInputs ReadInputs(const LocateRequest& request);

struct LocateResult {
  TargetLocation location;  // target unit
  std::string unit;
};

// Throws flexvi::Error unless there is one image, the target is found in it and the
// camera fits it (LocateTarget).
LocateResult Run(const LocateRequest& request, const LocateInputs& inputs,
                 const ProgressFn& progress = nullptr);
LocateResult Run(const LocateRequest& request, const ProgressFn& progress = nullptr);

}  // namespace flexvi::ops
