#include "flexvi/synth/truth_comparison.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include "flexvi/core/error.h"

namespace flexvi {

namespace {

// The rendered truth of every view's corners, in the detector's numbering (a chessboard
// may be numbered from either end).
std::vector<std::vector<Eigen::Vector2d>> TrueCorners(const Camera& truth, const Pattern& pattern,
                                                      const SynthSetOptions& o,
                                                      const std::vector<ViewObservations>& views) {
  const auto poses = RandomTargetPoses(truth, pattern, o.num_views, o.seed, o.poses);
  const TargetRenderer renderer(truth, pattern);
  std::vector<std::vector<Eigen::Vector2d>> out;
  for (const auto& v : views) {
    const std::string name = std::filesystem::path(v.file).filename().string();  // img_007.png
    size_t index = poses.size();
    if (name.size() >= 7 && name.compare(0, 4, "img_") == 0 &&
        std::all_of(name.begin() + 4, name.begin() + 7, [](char c) { return c >= '0' && c <= '9'; }))
      index = std::stoul(name.substr(4, 3));
    Require(index < poses.size(), "'" + v.file + "' is not an image of the rendered set (img_NNN.png)");
    std::vector<Eigen::Vector2d> t = renderer.TruePoints(poses[index]);
    Require(t.size() == v.image_points.size(), "'" + v.file + "' has not the pattern's number of corners");
    double forward = 0, backward = 0;
    for (size_t i = 0; i < t.size(); ++i) {
      forward += (v.image_points[i] - t[i]).norm();
      backward += (v.image_points[i] - t[t.size() - 1 - i]).norm();
    }
    if (backward < forward) std::reverse(t.begin(), t.end());
    out.push_back(t);
  }
  return out;
}

}  // namespace

TruthComparison CompareWithTruth(const Camera& truth, const Pattern& pattern, const SynthSetOptions& options,
                                 const std::vector<ViewObservations>& views, const MonoCalibrationResult& result) {
  TruthComparison c;
  const auto true_corners = TrueCorners(truth, pattern, options, views);
  double sq = 0;
  for (size_t v = 0; v < views.size(); ++v)
    for (size_t i = 0; i < views[v].image_points.size(); ++i) {
      sq += (views[v].image_points[i] - true_corners[v][i]).squaredNorm();
      ++c.corners;
    }
  Require(c.corners > 0, "no corner to compare with the truth");
  c.detection_rms_px = std::sqrt(sq / c.corners);
  std::vector<ViewObservations> ideal = views;
  std::mt19937 rng(static_cast<unsigned>(options.seed));
  std::normal_distribution<double> noise(0, c.detection_rms_px / std::sqrt(2.0));
  for (size_t v = 0; v < ideal.size(); ++v)
    for (size_t i = 0; i < ideal[v].image_points.size(); ++i)
      ideal[v].image_points[i] = true_corners[v][i] + Eigen::Vector2d(noise(rng), noise(rng));
  c.on_true_corners = CalibrateCamera(ideal, truth.width(), truth.height(), {});
  for (int i = 0; i < 9; ++i) {
    const double t = truth.params()[i];
    c.z[i] = (result.camera.params()[i] - t) / result.std_dev[i];
    c.z_on_true_corners[i] = (c.on_true_corners.camera.params()[i] - t) / c.on_true_corners.std_dev[i];
    c.beyond_3_sigma += std::abs(c.z[i]) > 3;
    c.beyond_3_sigma_on_true_corners += std::abs(c.z_on_true_corners[i]) > 3;
    if (std::abs(c.z[i]) > std::abs(c.z[c.worst])) c.worst = i;
  }
  // Distortion terms trade off against each other (k2 against k3 above all), so the
  // telling number is how far the two models put the same ray apart, over the image.
  double sum = 0;
  int rays = 0;
  for (int y = 0; y < truth.height(); y += 32)
    for (int x = 0; x < truth.width(); x += 32) {
      const Eigen::Vector2d xy = truth.Unproject(Eigen::Vector2d(x, y));
      const double e = (result.camera.Project(Eigen::Vector3d(xy.x(), xy.y(), 1)) - Eigen::Vector2d(x, y)).norm();
      c.projection_max_px = std::max(c.projection_max_px, e);
      sum += e;
      ++rays;
    }
  c.projection_mean_px = sum / rays;
  if (!result.rejected_points.empty()) {
    c.rejected_min_error_px = 1e300;
    for (const auto& p : result.rejected_points) {
      const double e = (views[p.view].image_points[p.point] - true_corners[p.view][p.point]).norm();
      c.rejected_min_error_px = std::min(c.rejected_min_error_px, e);
      c.rejected_max_error_px = std::max(c.rejected_max_error_px, e);
    }
    // Independent Gaussian errors of RMS s (both coordinates) exceed t with probability
    // exp(-t^2 / s^2).
    c.rejected_expected_by_noise =
        c.corners * std::exp(-c.rejected_min_error_px * c.rejected_min_error_px /
                             (c.detection_rms_px * c.detection_rms_px));
  }
  return c;
}

}  // namespace flexvi
