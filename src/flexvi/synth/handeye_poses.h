// Synthetic hand-eye pose sets for a known X, with chosen noise and planted outliers.
#pragma once

#include <cstdint>
#include <vector>

#include "flexvi/handeye/pose_set.h"

namespace flexvi {

struct SynthHandEyeOptions {
  int num_poses = 20;
  double camera_distance = 500.0;      // camera to target, pose unit (mm)
  double max_rotation_deg = 30.0;      // flange rotation about varied axes
  double max_translation = 80.0;       // flange position spread, pose unit
  // Noise on every robot pose (in the flange frame) and camera pose (in the camera frame),
  // Gaussian per axis.
  double rotation_noise_deg = 0.05;
  double translation_noise = 0.2;      // pose unit (per axis, Gaussian)
  // The true T_flange_camera's rotation vector (radians); e.g. length near pi for an X near
  // 180 degrees, as on the real rig.
  Eigen::Vector3d x_rotation_vector = Eigen::Vector3d(0.1, -0.2, 1.3);
  // Extra poses, each a copy of an earlier pose with the camera turned by half_turn_deg
  // about its optical axis: movements of about that angle (near 180 degrees the log map's
  // sign is ambiguous).
  int num_half_turns = 0;
  double half_turn_deg = 179.95;
  int num_outliers = 0;                // camera poses given a large extra error
  double outlier_rotation_deg = 2.0;
  double outlier_translation = 10.0;
  uint64_t seed = 1;
  void Check() const;
};

struct SynthHandEyeSet {
  PoseSet poses;                 // noisy
  Rigid3 T_flange_camera;        // truth
  Rigid3 T_base_target;          // truth
  std::vector<int> outliers;     // indices of planted outlier poses
};

SynthHandEyeSet MakeSyntheticHandEye(const SynthHandEyeOptions& options);

}  // namespace flexvi
