#include "flexvi/ops/locate.h"

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/text.h"
#include "flexvi/io/camera_yaml.h"
#include "flexvi/pipeline/image_sets.h"

namespace flexvi::ops {

LocateInputs ReadInputs(const LocateRequest& request) {
  request.Check();
  LocateInputs in;
  in.camera = ReadOpenCVCamera(request.camera);
  in.camera_name = "camera file " + Quote(request.camera);
  in.pattern = Pattern::Parse(request.pattern);
  in.images = ExpandImageSet(request.images);
  return in;
}

LocateResult Run(const LocateRequest& request, const LocateInputs& in,
                 const ProgressFn& progress) {
  request.Check();
  Require(in.images.size() == 1,
          "give one image (the glob matches " + std::to_string(in.images.size()) + ")");
  const auto detections = DetectImages(in.images, in.pattern,
                                       request.detection.ToDetectorOptions(), progress);
  LocateResult r;
  try {
    r.location = LocateTarget(in.camera, in.pattern, detections[0]);
  } catch (const Error& e) {
    throw Error("cannot locate the target in " + Quote(detections[0].file) + " with " +
                in.camera_name + ": " + e.what());
  }
  r.unit = in.pattern.unit;
  return r;
}

LocateResult Run(const LocateRequest& request, const ProgressFn& progress) {
  return Run(request, ReadInputs(request), progress);
}

}  // namespace flexvi::ops
