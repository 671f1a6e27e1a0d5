#include "flexvi/pipeline/image_sets.h"

#include <algorithm>
#include <filesystem>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/text.h"

namespace flexvi {

std::vector<Detection> DetectImages(const std::vector<std::string>& files, const Pattern& pattern,
                                    const DetectorOptions& options, const ProgressFn& progress) {
  auto detections = DetectImageSet(files, pattern, options, progress);
  size_t found = 0;
  for (const auto& d : detections) found += d.found;
  Require(found > 0, "the pattern " + pattern.ToString() + " was found in none of the " +
                         std::to_string(files.size()) +
                         " images: check the pattern (inner corners, e.g. 9x7 for a 10x8-square board)");
  return detections;
}

std::vector<std::pair<std::string, std::string>> StereoImagePairs(const std::string& left, const std::string& right,
                                                                  const std::string& pairs_file,
                                                                  std::vector<std::string>* unmatched) {
  std::vector<std::pair<std::string, std::string>> files;
  if (!pairs_file.empty()) {
    files = ParsePairsList(ReadFile(pairs_file, kListFile), pairs_file);
    for (size_t i = 0; i < files.size(); ++i) {
      const auto& [l, r] = files[i];
      // Inside read roots (the service), a name is judged before the file is looked at,
      // and never quoted (the list may be a hard link to any file: its lines are not
      // told).
      if (const auto* roots = CurrentNamedReadRoots()) {
        try {
          for (const std::string* f : {&l, &r}) RequireLexicallyInside(*roots, *f, "image");
        } catch (const Error&) {
          throw Error("pairs list " + Quote(pairs_file) +
                      " names a file outside the service's image roots (--image-root): give absolute paths inside them, "
                      "without '..'");
        }
      }
      Require(FileExistsForReading(l) && FileExistsForReading(r),
              "pairs list " + Quote(pairs_file) + " names a missing file in " +
                  (CurrentReadRoots() ? "its pair " + std::to_string(i + 1) +
                                            " (inside the service's image roots)"
                                      : Quote(l + "," + r)) +
                  ": fix the list");
    }
  } else {
    Require(!left.empty() && !right.empty(), "give both the left and the right image set (or a pairs list)");
    std::vector<std::string> none;
    files = PairImagesByNumber(ExpandImageSet(left), ExpandImageSet(right), unmatched ? unmatched : &none);
  }
  Require(!files.empty(), "no image pairs: the left and right file names share no number (give a pairs list)");
  return files;
}

StereoDetections DetectStereoPairs(const std::vector<std::pair<std::string, std::string>>& files,
                                   const Pattern& pattern, const DetectorOptions& options,
                                   const ProgressFn& progress) {
  StereoDetections out;
  Require(!files.empty(), "no image pairs");
  std::vector<std::string> left, right;
  for (const auto& [l, r] : files) {
    std::error_code ec;
    Require(!std::filesystem::equivalent(l, r, ec),
            "pair " + Quote(l) + " / " + Quote(r) + " is one file twice: give each camera's own images");
    left.push_back(l);
    right.push_back(r);
  }
  std::vector<std::string> all = left;
  all.insert(all.end(), right.begin(), right.end());
  RequireDistinctImages(all);  // also a left image given as a right one
  const auto dl = DetectImageSet(left, pattern, options, RenamedStage(progress, "detecting left"));
  const auto dr = DetectImageSet(right, pattern, options, RenamedStage(progress, "detecting right"));
  Require(dl[0].width == dr[0].width && dl[0].height == dr[0].height,
          "left images are " + std::to_string(dl[0].width) + "x" + std::to_string(dl[0].height) +
              " but right images " + std::to_string(dr[0].width) + "x" + std::to_string(dr[0].height) +
              ": both cameras must have one image size");
  out.width = dl[0].width;
  out.height = dl[0].height;
  for (size_t i = 0; i < dl.size(); ++i) {
    if (!dl[i].found) out.not_found.emplace_back(dl[i].file, dl[i].reason);
    if (!dr[i].found) out.not_found.emplace_back(dr[i].file, dr[i].reason);
    if (!dl[i].found || !dr[i].found) continue;
    // The corners both cameras saw, by id (a ChArUco view may be partial).
    StereoPairObservations pair{dl[i].file, dr[i].file, {}, {}, {}};
    CommonPoints(pattern, dl[i], dr[i], &pair.object_points, &pair.left_points, &pair.right_points);
    if (static_cast<int>(pair.object_points.size()) < options.min_corners) {
      out.not_found.emplace_back(dl[i].file + " / " + dr[i].file,
                                 "only " + std::to_string(pair.object_points.size()) +
                                     " corners seen in both images, at least " + std::to_string(options.min_corners) +
                                     " needed");
      continue;
    }
    double differ = 0;
    for (size_t k = 0; k < pair.left_points.size(); ++k)
      differ = std::max(differ, (pair.left_points[k] - pair.right_points[k]).cwiseAbs().maxCoeff());
    // The same picture on both sides gives a rig with no baseline.
    Require(differ > 1e-6, "pair " + Quote(dl[i].file) + " / " + Quote(dr[i].file) +
                               " shows the target at the same pixels in both images (one image twice?): "
                               "give each camera's own images");
    out.pairs.push_back(std::move(pair));
  }
  return out;
}

std::vector<ViewObservations> StereoSide(const std::vector<StereoPairObservations>& pairs, bool left) {
  std::vector<ViewObservations> v;
  for (const auto& p : pairs)
    v.push_back({left ? p.left_file : p.right_file, p.object_points, left ? p.left_points : p.right_points});
  return v;
}

StereoStartingCameras StartingCamerasForStereo(const std::vector<StereoPairObservations>& pairs, int width,
                                               int height, const MonoCalibrationOptions& mono) {
  // Starting cameras only: the joint solve models the bow and rejects corners itself.
  MonoCalibrationOptions start = mono;
  start.estimate_board_warp = false;
  start.outlier_sigmas = 0;
  start.compute_std_dev = false;
  const MonoCalibrationResult left = CalibrateCamera(StereoSide(pairs, true), width, height, start);
  const MonoCalibrationResult right = CalibrateCamera(StereoSide(pairs, false), width, height, start);
  const size_t n = std::min(left.views.size(), right.views.size());
  std::vector<Eigen::Vector3d> t;
  for (size_t i = 0; i < n; ++i)
    t.push_back((right.views[i].T_camera_target * left.views[i].T_camera_target.Inverse()).translation());
  Eigen::Vector3d median;
  for (int k = 0; k < 3; ++k) {
    std::vector<double> c;
    for (const auto& v : t) c.push_back(v[k]);
    std::nth_element(c.begin(), c.begin() + c.size() / 2, c.end());
    median[k] = c[c.size() / 2];
  }
  size_t agree = 0;
  for (const auto& v : t) agree += (v - median).norm() <= 0.25 * median.norm();
  Require(2 * agree >= n, "only " + std::to_string(agree) + " of " + std::to_string(n) +
                              " pairs agree on where the right camera is relative to the left: the left and right "
                              "images of a pair were not taken at one moment (pairs mismatched, e.g. file numbers "
                              "shifted?): check the pairing or give a pairs list");
  return {left.camera, right.camera, agree, n};
}

void RequireCameraFitsImages(const Camera& camera, int width, int height, const std::string& camera_file) {
  Require(camera.width() == width && camera.height() == height,
          "camera file " + Quote(camera_file) + " is for " + std::to_string(camera.width()) + "x" +
              std::to_string(camera.height()) + " images but the images are " + std::to_string(width) + "x" +
              std::to_string(height) + ": give that camera's own calibration");
}

}  // namespace flexvi
