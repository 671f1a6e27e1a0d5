// Target detection in images: OpenCV's chessboard detector with sub-pixel refinement
// (or its sector-based detector), and circle grids. Corners are numbered canonically
// (see docs/conventions.md): a 9 x 7 board looks the same turned by 180 degrees and
// detectors number it from either end, so the numbering is fixed by the image geometry.
// Detections of an image set are computed in parallel and cached on disk, keyed by the
// image content and the detector settings.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "flexvi/core/progress.h"
#include "flexvi/image/image_codec.h"  // ReadImage, DecodeImage: the images detection reads
#include "flexvi/target/pattern.h"

namespace cv {
class Mat;
}

namespace flexvi {

struct DetectorOptions {
  // Chessboards: use cv::findChessboardCornersSB (sector-based, slower, more robust to
  // blur and partial lighting) instead of cv::findChessboardCorners + cornerSubPix.
  bool sector_based = false;
  // Images whose longer side exceeds this are searched at a reduced scale: OpenCV's search
  // can take 40 s on a 1360 x 1024 image where the board has another size than asked (a
  // wrong --pattern), about 2.5 s at 820 px, and takes 10 ms where the board is found
  // against 2 ms at 680 px. The image is reduced by the integer factor that brings its
  // longer side to this or below (1360 -> 680 px: blocks of 2 x 2 pixels averaged), and
  // cornerSubPix starts from the corners found there. Where that search fails, the search
  // at exactly this size is the gate of a search at full size (the real captures: 118 of
  // 120 images are found at 680 px, 119 at 820 px, the search at full size finds no more).
  // 0: search at full size only.
  int max_search_side_px = 820;
  // Chessboards: cornerSubPix starts from the corners of a search at full size where the
  // gate found the board (OpenCV's pipeline, and flexvi's before 2026-12; 4x slower)
  // instead of from the reduced-scale search's corners. --opencv-corners sets it.
  bool search_full_resolution = false;
  // cornerSubPix's winSize, i.e. half the side of its search window: 11 is OpenCV's
  // sample's Size(11, 11), a 23 x 23 window. On the real 1360 x 1024 captures it matters:
  // half-size 5 triangulates neighbour distances with twice the error (docs/benchmarks.md).
  int subpix_half_window = 11;
  // cornerSubPix stops when a step moves the corner less than this (pixels) or after
  // `subpix_max_iterations` steps.
  double subpix_epsilon_px = 0.01;
  int subpix_max_iterations = 30;
  // Chessboards: after cornerSubPix, refine each corner by point symmetry
  // (symmetric_corner.h), in a window whose half size is `symmetric_window_fraction` of
  // the distance to the corner's nearest grid neighbour, at most
  // `symmetric_max_half_window` pixels.
  bool symmetric_refinement = true;
  double symmetric_window_fraction = 0.5;
  int symmetric_max_half_window = 30;
  // Gaussian smoothing (sigma, pixels) of the image cornerSubPix refines on; 0: none.
  double subpix_blur_sigma_px = 1.0;
  // Boards whose corners carry ids (ChArUco): an image counts as showing the target when
  // at least this many corners are found, not all on one line (a pose needs 4 off a line;
  // 8 leave some redundancy against a corner gone wrong).
  int min_corners = 8;
  // Folder of the detection cache; empty disables caching. Default: $XDG_CACHE_HOME/flexvi
  // or ~/.cache/flexvi (see DefaultCacheDir()).
  std::string cache_dir;
  // Worker threads for an image set (default: all cores).
  int threads = 0;

  void Check() const;
  // A string identifying every setting that changes a detection (part of the cache key).
  std::string Key(const Pattern& pattern) const;
};

std::string DefaultCacheDir();

struct Detection {
  std::string file;
  int width = 0;
  int height = 0;
  bool found = false;
  std::string reason;                    // why not found (empty when found)
  // Patterns without ids: every point, in canonical order, pattern.Point(i) <-> points[i].
  // Patterns with ids (ChArUco): the points seen, pattern.Point(ids[k]) <-> points[k], ids
  // ascending.
  std::vector<Eigen::Vector2d> points;
  std::vector<int> ids;
  bool from_cache = false;
  // The pattern point index of points[k].
  int Id(size_t k) const { return ids.empty() ? static_cast<int>(k) : ids[k]; }
};

// The target-frame points of a detection's points, in their order.
std::vector<Eigen::Vector3d> DetectedObjectPoints(const Pattern& pattern, const Detection& d);

// The points two detections of one pattern both saw (by id), in the target frame and in
// each image.
void CommonPoints(const Pattern& pattern, const Detection& a, const Detection& b,
                  std::vector<Eigen::Vector3d>* object_points, std::vector<Eigen::Vector2d>* points_a,
                  std::vector<Eigen::Vector2d>* points_b);

// Images with a side below this many pixels show no target: detection refuses them
// (DetectImageSet throws naming the file; DetectInImage returns not found with the reason).
constexpr int kMinDetectionImageSide = 32;

// Detects the pattern in one greyscale image; never throws for a target not found.
Detection DetectInImage(const cv::Mat& grey, const Pattern& pattern, const DetectorOptions& options);

// Puts points detected for `pattern` into the canonical numbering (in place).
void CanonicaliseOrder(const Pattern& pattern, std::vector<Eigen::Vector2d>* points);

// Detects in every file, in parallel, using the cache. Throws flexvi::Error for an
// unreadable or corrupt image, or images of different sizes. `progress("detecting", done,
// total)` is called from worker threads as images complete.
std::vector<Detection> DetectImageSet(const std::vector<std::string>& files, const Pattern& pattern,
                                      const DetectorOptions& options, const ProgressFn& progress = nullptr);

// One detection cache entry (DetectionToJson's object for one image) for `pattern`:
// false, and *out untouched, for anything but well-typed JSON whose "found" entry has
// every pattern point, finite and inside the image (and a not-found entry none); for a
// pattern with ids, at least `min_corners` points with distinct, ascending, valid ids.
bool ParseCacheEntry(const std::string& text, const Pattern& pattern, Detection* out, int min_corners = 8);

// JSON text of detections ({"pattern": ..., "images": [...]}).
std::string DetectionsToJson(const Pattern& pattern, const std::vector<Detection>& detections);
// Reads what DetectionsToJson wrote.
std::vector<Detection> DetectionsFromJson(const std::string& json_text, Pattern* pattern);

}  // namespace flexvi
