#include "flexvi/target/detect.h"
#include "flexvi/target/aprilgrid.h"
#include "flexvi/target/charuco.h"
#include "flexvi/target/detect_stages.h"

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <mutex>

#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>  // the IMREAD_ flags only (image/image_codec.h decodes)
#include <opencv2/imgproc.hpp>

#include "flexvi/core/error.h"
#include "flexvi/core/finite_check.h"
#include "flexvi/core/files.h"
#include "flexvi/core/parallel.h"
#include "flexvi/core/text.h"
#include "flexvi/image/image_header.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace flexvi {

void DetectorOptions::Check() const {
  Require(subpix_half_window >= 1 && subpix_half_window <= 50,
          "sub-pixel window half-size must be 1..50 pixels");
  Require(max_search_side_px == 0 || max_search_side_px >= 200,
          "maximum search size must be 0 (off) or at least 200 pixels");
  Require(subpix_epsilon_px > 0 && subpix_max_iterations >= 1,
          "sub-pixel refinement needs a positive epsilon and at least one iteration");
  Require(threads >= 0, "thread count must not be negative");
  Require(min_corners >= 4, "a view needs at least 4 corners");
}

std::string DetectorOptions::Key(const Pattern& pattern) const {
  // Bump the version when detection code changes what it returns.
  return "v4;" + pattern.KindName() + ";" + std::to_string(pattern.columns) + "x" +
         std::to_string(pattern.rows) + ";sb=" + std::to_string(sector_based) +
         ";win=" + std::to_string(subpix_half_window) + ";eps=" + std::to_string(subpix_epsilon_px) +
         ";it=" + std::to_string(subpix_max_iterations) + ";blur=" + std::to_string(subpix_blur_sigma_px) +
         ";sym=" + std::to_string(symmetric_refinement) + "," +
         std::to_string(symmetric_window_fraction) + "," + std::to_string(symmetric_max_half_window) +
         ";side=" + std::to_string(max_search_side_px) + ";full=" + std::to_string(search_full_resolution) +
         (pattern.HasIds() ? ";board=" + pattern.ToString() + ";min=" + std::to_string(min_corners) : "") +
         // ChArUco detections of a wrong board size were cached before its markers were
         // checked against the layout (charuco.cc): those entries are not reused.
         (pattern.kind == PatternKind::kCharuco ? ";layout" : "");
}

std::string DefaultCacheDir() {
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
    return std::string(xdg) + "/flexvi";
  if (const char* home = std::getenv("HOME"); home && *home)
    return std::string(home) + "/.cache/flexvi";
  return "";
}

void CanonicaliseOrder(const Pattern& pattern, std::vector<Eigen::Vector2d>* points) {
  auto& p = *points;
  const int cols = pattern.columns, rows = pattern.rows;
  if (static_cast<int>(p.size()) != cols * rows || pattern.kind == PatternKind::kCirclesAsymmetric ||
      pattern.HasIds())
    return;
  // Right-handed in the image: row direction x column direction > 0 (y points down), as
  // for a board seen from its front. A mirrored numbering reverses each row.
  const Eigen::Vector2d along_row = p[cols - 1] - p[0];
  const Eigen::Vector2d along_col = p[(rows - 1) * cols] - p[0];
  if (along_row.x() * along_col.y() - along_row.y() * along_col.x() < 0) {
    for (int r = 0; r < rows; ++r)
      std::reverse(p.begin() + r * cols, p.begin() + (r + 1) * cols);
  }
  // The 180-degree ambiguity: point 0 is where the diagonal from it to the last point runs
  // along the image direction (cols-1, rows-1), i.e. top-left for an upright board.
  const Eigen::Vector2d diagonal = p.back() - p.front();
  if (diagonal.dot(Eigen::Vector2d(cols - 1, rows - 1)) < 0) std::reverse(p.begin(), p.end());
}

namespace {

// Makes OpenCV's own parallel loops serial while it lives (when `on`); restores them.
class SerialOpenCV {
 public:
  explicit SerialOpenCV(bool on) : saved_(on ? cv::getNumThreads() : -1) {
    if (on) cv::setNumThreads(1);
  }
  ~SerialOpenCV() {
    if (saved_ >= 0) cv::setNumThreads(saved_);
  }

 private:
  int saved_;
};

}  // namespace

std::vector<Eigen::Vector3d> DetectedObjectPoints(const Pattern& pattern, const Detection& d) {
  std::vector<Eigen::Vector3d> out;
  for (size_t k = 0; k < d.points.size(); ++k) out.push_back(pattern.Point(d.Id(k)));
  return out;
}

void CommonPoints(const Pattern& pattern, const Detection& a, const Detection& b,
                  std::vector<Eigen::Vector3d>* object_points, std::vector<Eigen::Vector2d>* points_a,
                  std::vector<Eigen::Vector2d>* points_b) {
  object_points->clear();
  points_a->clear();
  points_b->clear();
  std::vector<int> in_b(pattern.NumPoints(), -1);
  for (size_t k = 0; k < b.points.size(); ++k) in_b[b.Id(k)] = static_cast<int>(k);
  for (size_t k = 0; k < a.points.size(); ++k) {
    const int j = in_b[a.Id(k)];
    if (j < 0) continue;
    object_points->push_back(pattern.Point(a.Id(k)));
    points_a->push_back(a.points[k]);
    points_b->push_back(b.points[j]);
  }
}

Detection DetectInImage(const cv::Mat& grey, const Pattern& pattern,
                        const DetectorOptions& options) {
  if (grey.cols < kMinDetectionImageSide || grey.rows < kMinDetectionImageSide) {
    // OpenCV's detectors assert on tiny images (a 14 x 14 image gives the chessboard
    // detector an adaptive threshold block of 1 pixel).
    Detection d;
    d.width = grey.cols;
    d.height = grey.rows;
    d.reason = "the image is " + std::to_string(grey.cols) + "x" + std::to_string(grey.rows) +
               " pixels, too small to show a target (at least " + std::to_string(kMinDetectionImageSide) + " a side)";
    return d;
  }
  if (pattern.kind == PatternKind::kCharuco) return DetectCharuco(grey, pattern, options);
  if (pattern.kind == PatternKind::kAprilGrid) return DetectAprilGrid(grey, pattern, options);
  const cv::Size size(pattern.columns, pattern.rows);
  std::vector<cv::Point2f> corners;
  bool found = false;
  switch (pattern.kind) {
    case PatternKind::kChessboard:
      if (options.sector_based) {
        found = cv::findChessboardCornersSB(grey, size, corners,
                                            cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_ACCURACY);
      } else {
        found = detect_stages::FindChessboard(grey, size, options, &corners);
        if (found) detect_stages::RefineChessboardCorners(grey, size, options, &corners);
      }
      break;
    case PatternKind::kCirclesSymmetric:
      found = cv::findCirclesGrid(grey, size, corners, cv::CALIB_CB_SYMMETRIC_GRID);
      break;
    case PatternKind::kCirclesAsymmetric:
      found = cv::findCirclesGrid(grey, size, corners, cv::CALIB_CB_ASYMMETRIC_GRID);
      break;
    case PatternKind::kCharuco:
    case PatternKind::kAprilGrid:
      break;  // DetectCharuco, DetectAprilGrid above
  }
  return detect_stages::FinishDetection(pattern, grey.size(), found, corners);
}

namespace {

json DetectionToJson(const Detection& d) {
  json j = {{"file", d.file}, {"width", d.width}, {"height", d.height}, {"found", d.found}};
  if (!d.found) j["reason"] = d.reason;
  json pts = json::array();
  for (const auto& p : d.points) pts.push_back({p.x(), p.y()});
  j["points"] = pts;
  if (!d.ids.empty()) j["ids"] = d.ids;
  return j;
}

Detection DetectionFromJson(const json& j) {
  Detection d;
  d.file = j.value("file", "");
  d.width = j.at("width");
  d.height = j.at("height");
  d.found = j.at("found");
  d.reason = j.value("reason", "");
  for (const auto& p : j.at("points")) d.points.emplace_back(p.at(0), p.at(1));
  if (j.contains("ids"))
    for (const auto& id : j.at("ids")) d.ids.push_back(id);
  return d;
}

}  // namespace

bool ParseCacheEntry(const std::string& text, const Pattern& pattern, Detection* out, int min_corners) {
  Detection d;
  try {
    const json j = json::parse(text);
    if (!j.is_object() || !j.contains("width") || !j.contains("height") || !j.contains("found") ||
        !j.contains("points") || !j["width"].is_number_integer() || !j["height"].is_number_integer() ||
        !j["found"].is_boolean() || !j["points"].is_array() || j["width"].get<int64_t>() < 1 ||
        j["width"].get<int64_t>() > 1000000 || j["height"].get<int64_t>() < 1 ||
        j["height"].get<int64_t>() > 1000000)
      return false;
    if (j.contains("ids")) {
      if (!j["ids"].is_array()) return false;
      for (const auto& id : j["ids"])
        if (!id.is_number_integer() || id.get<int64_t>() < 0 || id.get<int64_t>() >= pattern.NumPoints()) return false;
    }
    d = DetectionFromJson(j);
    if (j.contains("reason") && !j["reason"].is_string()) return false;
    for (const auto& p : j["points"])
      if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number()) return false;
  } catch (const json::exception&) {
    return false;
  }
  if (d.width < 1 || d.height < 1 || d.width > 1000000 || d.height > 1000000) return false;
  // Found means every point of the pattern (with ids: at least min_corners, ids distinct
  // and ascending), inside the image; not found means none.
  if (pattern.HasIds()) {
    if (d.ids.size() != d.points.size()) return false;
    if (d.found != (static_cast<int>(d.points.size()) >= min_corners)) return false;
    for (size_t k = 1; k < d.ids.size(); ++k)
      if (d.ids[k] <= d.ids[k - 1]) return false;
  } else {
    if (!d.ids.empty()) return false;
    if (d.found != (static_cast<int>(d.points.size()) == pattern.NumPoints())) return false;
  }
  if (!d.found && !d.points.empty()) return false;
  for (const auto& p : d.points)
    if (!p.allFinite() || p.x() < -1 || p.y() < -1 || p.x() > d.width || p.y() > d.height) return false;
  *out = d;
  return true;
}

std::vector<Detection> DetectImageSet(const std::vector<std::string>& files, const Pattern& pattern,
                                      const DetectorOptions& options, const ProgressFn& progress) {
  options.Check();
  const std::string key = options.Key(pattern);
  const uint64_t key_hash = Fnv1a64(key.data(), key.size());
  if (!options.cache_dir.empty()) {
    std::error_code ec;
    fs::create_directories(options.cache_dir, ec);  // An unusable cache only costs time.
  }
  std::vector<Detection> out(files.size());
  std::atomic<size_t> done{0};
  const int threads = options.threads > 0 ? options.threads : DefaultThreadCount();
  // One image per worker thread, and OpenCV serial inside it: OpenCV's own workers (TBB
  // in Debian's build) would contend with ours for the same cores (docs/benchmarks.md).
  const SerialOpenCV serial_opencv(threads > 1 && files.size() > 1);
  ParallelFor(files.size(), threads, [&](size_t i) {
    const std::string bytes = ReadImageFile(files[i]);
    const std::string cache_file =
        options.cache_dir.empty()
            ? ""
            : options.cache_dir + "/" +
                  HexString(Fnv1a64(bytes.data(), bytes.size(), key_hash)) + ".json";
    if (!cache_file.empty() && FileExists(cache_file)) {
      // A corrupt or inconsistent cache entry is detected again (and rewritten).
      if (ParseCacheEntry(ReadOwnFile(cache_file), pattern, &out[i], options.min_corners)) {
        out[i].file = files[i];
        out[i].from_cache = true;
      } else {
        out[i] = Detection();
      }
    }
    if (!out[i].from_cache) {
      const cv::Mat grey = DecodeImage(files[i], bytes, cv::IMREAD_GRAYSCALE);
      Require(grey.cols >= kMinDetectionImageSide && grey.rows >= kMinDetectionImageSide,
              "image " + Quote(files[i]) + " is " + std::to_string(grey.cols) + "x" + std::to_string(grey.rows) +
                  " pixels, too small to show a target (at least " + std::to_string(kMinDetectionImageSide) +
                  " a side): remove it from the set");
      out[i] = DetectInImage(grey, pattern, options);
      out[i].file = files[i];
      if (!cache_file.empty()) {
        try {
          WriteFileAtomically(cache_file, DetectionToJson(out[i]).dump());
        } catch (const Error&) {
          // A read-only cache is not an error: the run only repeats detection next time.
        }
      }
    }
    const size_t n = ++done;
    if (progress) progress("detecting", n, files.size());
  });
  for (const auto& d : out) {
    Require(d.width == out.front().width && d.height == out.front().height,
            "images differ in size ('" + out.front().file + "' is " +
                std::to_string(out.front().width) + "x" + std::to_string(out.front().height) +
                ", '" + d.file + "' is " + std::to_string(d.width) + "x" +
                std::to_string(d.height) + "): give one camera's images per set");
  }
  return out;
}

std::string DetectionsToJson(const Pattern& pattern, const std::vector<Detection>& detections) {
  json j = {{"pattern", pattern.ToString()},
            {"point_order", "row-major: point i is (i % columns, i / columns) * spacing"},
            {"unit", pattern.unit}};
  json images = json::array();
  for (const auto& d : detections) images.push_back(DetectionToJson(d));
  j["images"] = images;
  return FiniteJsonText(j);
}

std::vector<Detection> DetectionsFromJson(const std::string& text, Pattern* pattern) {
  try {
    const json j = json::parse(text);
    if (pattern) *pattern = Pattern::Parse(j.at("pattern"));
    std::vector<Detection> out;
    for (const auto& im : j.at("images")) out.push_back(DetectionFromJson(im));
    return out;
  } catch (const json::parse_error& e) {
    throw Error("detections file is not valid JSON (a syntax error at byte " + std::to_string(e.byte) +
                "): regenerate it with 'flexvi detect'");
  } catch (const json::exception& e) {
    throw Error("detections file is not valid flexvi JSON (" + ShortReason(e.what()) +
                "): regenerate it with 'flexvi detect'");
  }
}

}  // namespace flexvi
