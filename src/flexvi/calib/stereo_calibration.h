// Stereo rig calibration: both cameras' intrinsics and the rig's relative pose, solved
// jointly on Ceres (each pair's target pose is shared by the two cameras), or with the
// intrinsics held fixed. Same objective as cv::stereoCalibrate (squared pixel errors of
// both cameras), plus the board bow and the corner rejection of the camera solver.
//
// Real captures hold pairs that are not pairs: a hand-held board moves between the two
// exposures, and symmetric boards are numbered from different ends. Before the joint
// solve, numbering is made consistent per pair and inconsistent pairs are found from a
// robust starting rig (the pair whose relative pose agrees best with all others) by their
// epipolar error, so a wrong pair never enters the solve. Every rejected pair is listed
// with its reason and error.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "flexvi/calib/mono_calibration.h"

namespace flexvi {

struct StereoPairObservations {
  std::string left_file, right_file;
  std::vector<Eigen::Vector3d> object_points;  // target frame
  std::vector<Eigen::Vector2d> left_points;    // pixels, same order as object_points
  std::vector<Eigen::Vector2d> right_points;
};

struct StereoCalibrationOptions {
  MonoCalibrationOptions mono;           // model, flags, bow, corner rejection (both cameras)
  bool fix_intrinsics = false;           // keep the given cameras' intrinsics
  bool reject_inconsistent_pairs = true; // epipolar gate (off for OpenCV-comparable runs)
  // A pair is rejected when its rigid-board RMS (RigidPairRms) exceeds
  // max(min_gate_px, gate_factor * the median pair's).
  double min_gate_px = 0.8;
  double gate_factor = 3.0;
  // Metric depth (not in OpenCVCompatible()): after the joint solve, scale both cameras'
  // focal lengths (the direction the reprojection error hardly constrains) until the used
  // pairs' triangulated neighbour distances match the target's spacing on average; the
  // other parameters are re-solved. Not with fix_intrinsics.
  bool metric_focal_scale = true;
  double metric_scale_step = 0.005;   // first secant step (relative scale)
  double metric_tolerance = 5e-6;     // stop when the mean distance error is below this
                                      // fraction of the spacing (0.0001 mm on 20 mm)
  double metric_max_scale = 0.05;     // never scale by more than this (relative)
  void Check() const;
  static StereoCalibrationOptions OpenCVCompatible();
};

struct StereoPairReport {
  std::string left_file, right_file;
  double left_rms_px = 0, right_rms_px = 0;  // reprojection (used pairs)
  double epipolar_rms_px = 0;                // distance of right points to their epipolar lines
  double rigid_rms_px = 0;                   // one board pose for both views (RigidPairRms)
  bool used = true;
  bool right_renumbered = false;             // right corners were numbered from the other end
  std::string reason;                        // why rejected
};

struct StereoCalibrationResult {
  Camera left, right;
  Rigid3 T_right_left;               // OpenCV's R, T: x_right = R x_left + T
  Eigen::Matrix3d E = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d F = Eigen::Matrix3d::Zero();  // normalised so that F(2,2) = 1
  double rms_px = 0;                 // over both cameras' points used (cv::stereoCalibrate's)
  Eigen::Vector2d board_warp = Eigen::Vector2d::Zero();
  bool board_warp_estimated = false;
  std::vector<StereoPairReport> pairs;
  int pairs_used = 0;
  int corners_rejected = 0;
  // Metric depth step: the focal-length scale applied (1: none), and the used pairs' mean
  // triangulated neighbour-distance error before and after it (target unit).
  double focal_scale = 1.0;
  double metric_bias_before = 0, metric_bias_after = 0;
  std::string metric_note;  // why the step was not applied, if it was not
};

// `left` and `right` are the cameras' initial (or, with fix_intrinsics, final) models;
// pass cameras from CalibrateCamera on each camera's own views. Throws flexvi::Error when
// fewer than 3 consistent pairs remain.
StereoCalibrationResult CalibrateStereo(const std::vector<StereoPairObservations>& pairs,
                                        const Camera& left, const Camera& right,
                                        const StereoCalibrationOptions& options);

// How well one rigid board pose explains both views of a pair under a rig: the RMS
// reprojection error (pixels, both cameras) of the best T_left_target, found by Ceres from
// the left view's PnP pose. A board that moved between the two exposures cannot be fitted,
// also when it moved along the epipolar lines, where the epipolar error misses it.
double RigidPairRms(const Camera& left, const Camera& right, const Rigid3& T_right_left,
                    const std::vector<Eigen::Vector3d>& object_points,
                    const std::vector<Eigen::Vector2d>& left_points,
                    const std::vector<Eigen::Vector2d>& right_points, Rigid3* T_left_target = nullptr);

// A planar target's pose in one camera from its points (IPPE, then iterative PnP).
Rigid3 SolveTargetPose(const Camera& camera, const std::vector<Eigen::Vector3d>& object_points,
                       const std::vector<Eigen::Vector2d>& image_points);

// Epipolar RMS (pixels in the right image) of a pair under a rig.
double EpipolarRms(const Camera& left, const Camera& right, const Rigid3& T_right_left,
                   const std::vector<Eigen::Vector2d>& left_points,
                   const std::vector<Eigen::Vector2d>& right_points);

Eigen::Matrix3d EssentialMatrix(const Rigid3& T_right_left);
Eigen::Matrix3d FundamentalMatrix(const Camera& left, const Camera& right, const Rigid3& T_right_left);

}  // namespace flexvi
