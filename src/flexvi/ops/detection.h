// The detection options every operation that reads images shares (calibrate camera,
// stereo, hand-eye, detect, validate, the experiments), defined once: the command line's
// --detector, --opencv-corners, --min-corners, ..., the service's and Python's keys.
#pragma once

#include <string>

#include "flexvi/ops/option_spec.h"
#include "flexvi/target/detect.h"

namespace flexvi::ops {

struct DetectionRequest {
  std::string detector = "classic";  // classic (findChessboardCorners) | sector (findChessboardCornersSB)
  bool opencv_corners = false;       // cornerSubPix alone on the raw image, as OpenCV's sample
  int min_corners = 8;               // boards with ids: a view counts with at least this many corners
  std::string cache;                 // detection cache folder; empty: the default (~/.cache/flexvi)
  bool no_cache = false;             // detect again, neither read nor write the cache
  int threads = 0;                   // worker threads; 0: all cores

  template <class V>
  void VisitOptions(V& v) {
    v(Opt("detector", "chessboard detector: classic (findChessboardCorners) or sector (SB)")
          .Choices({"classic", "sector"}),
      detector);
    v(Opt("opencv_corners", "corners as OpenCV's sample: cornerSubPix on the raw image, no symmetry refinement"),
      opencv_corners);
    v(Opt("min_corners",
          "boards with ids (charuco, aprilgrid): an image or pair counts with at least this many corners")
          .Range(4, 100000),
      min_corners);
    // Where the cache is and how many threads run are the host's business: the service
    // sets them from its own flags.
    v(Opt("cache", "detection cache folder (default ~/.cache/flexvi)").CommandLineOnly(), cache);
    v(Opt("no_cache", "detect again, ignore and do not write the cache").CommandLineOnly(), no_cache);
    v(Opt("threads", "worker threads (default: all cores)").Range(0, 1024).NotInRequests(), threads);
  }

  void Check() const { CheckOptions(*this); }
  // The detector's settings (checked). The cache folder is DefaultCacheDir() when `cache`
  // is empty, none with `no_cache`.
  DetectorOptions ToDetectorOptions() const;
};

}  // namespace flexvi::ops
