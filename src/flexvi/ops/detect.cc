#include "flexvi/ops/detect.h"

#include "flexvi/core/files.h"
#include "flexvi/pipeline/image_sets.h"

namespace flexvi::ops {

DetectResult Run(const DetectRequest& request, const Pattern& pattern,
                 const std::vector<std::string>& files, const ProgressFn& progress) {
  DetectResult r;
  r.pattern = pattern;
  r.detections =
      DetectImages(files, pattern, request.detection.ToDetectorOptions(), progress);
  for (const auto& d : r.detections) r.found += d.found;
  return r;
}

DetectResult Run(const DetectRequest& request, const ProgressFn& progress) {
  request.Check();
  const Pattern pattern = Pattern::Parse(request.pattern);
  return Run(request, pattern, ExpandImageSet(request.images), progress);
}

std::string ToJsonText(const DetectResult& r) {
  return DetectionsToJson(r.pattern, r.detections);
}

}  // namespace flexvi::ops
