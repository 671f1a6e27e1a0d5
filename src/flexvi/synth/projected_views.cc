#include "flexvi/synth/projected_views.h"

#include <random>

namespace flexvi {

std::vector<ViewObservations> ProjectedViews(const Camera& camera, const Pattern& pattern, int count,
                                             double noise_px, uint64_t seed, const PoseSamplingOptions& poses) {
  std::mt19937 rng(static_cast<uint32_t>(seed));
  std::normal_distribution<double> noise(0, noise_px);
  std::vector<ViewObservations> views;
  for (const Rigid3& pose : RandomTargetPoses(camera, pattern, count, seed, poses)) {
    ViewObservations v;
    v.object_points = pattern.Points();
    for (const auto& p : v.object_points) {
      Eigen::Vector2d px = camera.Project(pose * p);
      if (noise_px > 0) px += Eigen::Vector2d(noise(rng), noise(rng));
      v.image_points.push_back(px);
    }
    views.push_back(v);
  }
  return views;
}

Detection ProjectedDetection(const Camera& camera, const Pattern& pattern, const Rigid3& T_camera_target,
                             double noise_px, std::mt19937_64* rng, const std::string& file) {
  std::normal_distribution<double> n(0, noise_px);
  Detection d;
  d.file = file;
  d.width = camera.width();
  d.height = camera.height();
  d.found = true;
  for (const auto& p : pattern.Points()) d.points.push_back(camera.Project(T_camera_target * p) + Eigen::Vector2d(n(*rng), n(*rng)));
  return d;
}

}  // namespace flexvi
