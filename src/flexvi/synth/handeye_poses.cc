#include "flexvi/synth/handeye_poses.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "flexvi/core/error.h"

namespace flexvi {

void SynthHandEyeOptions::Check() const {
  Require(num_poses >= 3, "synthetic hand-eye sets need at least 3 poses");
  Require(num_outliers >= 0 && num_outliers < num_poses, "outliers must be fewer than poses");
  Require(num_poses <= 100000 && num_half_turns >= 0 && num_half_turns <= 100000,
          "synthetic hand-eye sets hold at most 100000 poses and 100000 half turns");
  // Bounds that keep every pose a rotation and every translation far below the pose
  // reader's 1e9 (NaN fails every comparison, so it is refused too).
  const auto within = [](double v, double lo, double hi) { return v >= lo && v <= hi; };
  Require(within(camera_distance, 1e-3, 1e6), "the camera's distance to the target must be in [0.001, 1e6] (mm)");
  Require(within(max_rotation_deg, 0, 180), "the largest flange rotation must be in [0, 180] degrees");
  Require(within(max_translation, 0, 1e6), "the flange position spread must be in [0, 1e6] (mm)");
  Require(within(rotation_noise_deg, 0, 180), "the rotation noise must be in [0, 180] degrees");
  Require(within(translation_noise, 0, 1e6), "the translation noise must be in [0, 1e6] (mm)");
  Require(within(half_turn_deg, -360, 360), "the half turn must be in [-360, 360] degrees");
  Require(within(outlier_rotation_deg, 0, 180) && within(outlier_translation, 0, 1e6),
          "outlier errors must be in [0, 180] degrees and [0, 1e6] (mm)");
  Require(x_rotation_vector.allFinite() && x_rotation_vector.norm() <= 2 * M_PI,
          "the true T_flange_camera's rotation vector must be finite, at most 2 pi long");
}

SynthHandEyeSet MakeSyntheticHandEye(const SynthHandEyeOptions& o) {
  o.Check();
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> n01(0, 1);
  const double deg = M_PI / 180.0;
  auto random_unit = [&]() {
    Eigen::Vector3d v(n01(rng), n01(rng), n01(rng));
    return Eigen::Vector3d(v.normalized());
  };
  SynthHandEyeSet s;
  // A camera mounted 100 mm off the flange, looking along the flange's z, turned a bit.
  s.T_flange_camera = Rigid3::FromAxisAngle(o.x_rotation_vector, Eigen::Vector3d(40, -90, 120));
  s.T_base_target = Rigid3::FromAxisAngle(Eigen::Vector3d(0.05, 0.02, 0.6), Eigen::Vector3d(900, 300, 50));
  // Nominal camera pose: camera_distance above the target centre (target z up), its
  // optical axis (z) pointing down at it.
  const Rigid3 T_target_camera0 =
      Rigid3::FromAxisAngle(Eigen::Vector3d(M_PI, 0, 0), Eigen::Vector3d(60, 40, o.camera_distance));
  const Eigen::Vector3d centre(60, 40, 0);
  auto noise = [&]() {
    const Eigen::Vector3d dr(n01(rng), n01(rng), n01(rng)), dt(n01(rng), n01(rng), n01(rng));
    return Rigid3::FromAxisAngle(dr * o.rotation_noise_deg * deg, dt * o.translation_noise);
  };
  s.poses.unit = "mm";
  s.poses.source = "synthetic";
  std::vector<Rigid3> T_target_cameras;
  for (int i = 0; i < o.num_poses + o.num_half_turns; ++i) {
    if (i >= o.num_poses) {
      // A half turn about the optical axis of an earlier pose's camera.
      const Rigid3 T_target_camera =
          T_target_cameras[(i - o.num_poses) % o.num_poses] *
          Rigid3::FromAxisAngle(Eigen::Vector3d(0, 0, o.half_turn_deg * deg), Eigen::Vector3d::Zero());
      const Rigid3 T_base_flange = s.T_base_target * T_target_camera * s.T_flange_camera.Inverse();
      s.poses.T_base_flange.push_back(T_base_flange * noise());
      s.poses.T_camera_target.push_back(noise() * T_target_camera.Inverse());
      continue;
    }
    // Turn the camera about the target centre, about a random axis, then shift it.
    const Rigid3 turn = Rigid3(Eigen::Matrix3d::Identity(), centre) *
                        Rigid3::FromAxisAngle(random_unit() * (0.3 + 0.7 * std::abs(u(rng))) * o.max_rotation_deg * deg,
                                              Eigen::Vector3d::Zero()) *
                        Rigid3(Eigen::Matrix3d::Identity(), -centre);
    const Rigid3 shift(Eigen::Matrix3d::Identity(),
                       Eigen::Vector3d(u(rng), u(rng), 0.3 * u(rng)) * o.max_translation);
    const Rigid3 T_target_camera = shift * turn * T_target_camera0;
    T_target_cameras.push_back(T_target_camera);
    const Rigid3 T_base_flange = s.T_base_target * T_target_camera * s.T_flange_camera.Inverse();
    // Robot error at the flange (its frame), camera error in the camera frame.
    s.poses.T_base_flange.push_back(T_base_flange * noise());
    s.poses.T_camera_target.push_back(noise() * T_target_camera.Inverse());
  }
  std::vector<int> idx(o.num_poses);  // outliers among the ordinary poses
  std::iota(idx.begin(), idx.end(), 0);
  std::shuffle(idx.begin(), idx.end(), rng);
  for (int k = 0; k < o.num_outliers; ++k) {
    const int i = idx[k];
    s.outliers.push_back(i);
    s.poses.T_camera_target[i] =
        Rigid3::FromAxisAngle(random_unit() * o.outlier_rotation_deg * deg, random_unit() * o.outlier_translation) *
        s.poses.T_camera_target[i];
  }
  std::sort(s.outliers.begin(), s.outliers.end());
  return s;
}

}  // namespace flexvi
