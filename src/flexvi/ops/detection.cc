#include "flexvi/ops/detection.h"

namespace flexvi::ops {

DetectorOptions DetectionRequest::ToDetectorOptions() const {
  Check();
  DetectorOptions o;
  o.sector_based = detector == "sector";
  o.cache_dir = no_cache ? "" : (cache.empty() ? DefaultCacheDir() : cache);
  o.threads = threads;
  o.min_corners = min_corners;
  if (opencv_corners) {
    o.symmetric_refinement = false;
    o.subpix_blur_sigma_px = 0;
    o.search_full_resolution = true;
  }
  return o;
}

}  // namespace flexvi::ops
