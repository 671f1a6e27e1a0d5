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
  // ... but at most this times the pairs' median RMS of each view under its own board pose
  // (stereo_stages::MedianOwnViewRms): when most pairs moved between their exposures, 3x
  // their median (3.7 px in a 29-pair segment of the real captures) would pass them all.
  double max_gate_view_factor = 6.0;
  // A warning when the rig's RMS exceeds this times that own-view RMS.
  double misfit_warning_factor = 3.0;
  // Metric depth (not in OpenCVCompatible()): after the joint solve, scale both cameras'
  // focal lengths (the direction the reprojection error hardly constrains) until the used
  // pairs' triangulated neighbour distances match the target's spacing on average; the
  // other parameters are re-solved. Not with fix_intrinsics.
  bool metric_focal_scale = true;
  double metric_scale_step = 0.005;   // first secant step (relative scale)
  double metric_tolerance = 5e-6;     // stop when the mean distance error is below this
                                      // fraction of the spacing (0.0001 mm on 20 mm)
  double metric_max_scale = 0.05;     // never scale by more than this (relative)
  // The step is kept only when it helps held-out pairs: k-fold cross-validation over the
  // pairs (contiguous blocks, in the given order), each fold calibrated with and without
  // the step on the other pairs and checked on its own (CheckNeighbourDistances); the step
  // is applied when the held-out bias (mean neighbour-distance error, what the step
  // corrects) is smaller with it over all folds' distances together and in most folds.
  // 0: apply without cross-validating. Needs at least `metric_min_pairs_per_fold`
  // pairs a fold; with fewer the step is not applied (and the note says why).
  int metric_cv_folds = 5;
  int metric_min_pairs_per_fold = 4;
  // The solves that only decide which pairs and corners to keep stop at these looser
  // tolerances (the final solve uses mono's); each next one starts where the last ended.
  double selection_function_tolerance = 1e-7;
  double selection_gradient_tolerance = 1e-10;
  double selection_parameter_tolerance = 1e-8;
  void Check() const;
  static StereoCalibrationOptions OpenCVCompatible();
};

struct StereoPairReport {
  std::string left_file, right_file;
  // Each view's reprojection RMS under the final cameras (and bow): a used pair's under the
  // joint solve's board pose and the rig, a rejected pair's views each under its own best
  // board pose (what a PnP of that view with the final camera gives).
  double left_rms_px = 0, right_rms_px = 0;
  double epipolar_rms_px = 0;                // distance of right points to their epipolar lines
  double rigid_rms_px = 0;                   // one board pose for both views (RigidPairRms)
  bool used = true;
  bool right_renumbered = false;             // right corners were numbered from the other end
  std::string reason;                        // why rejected
  // The corners the joint solve rejected (used pairs): indices into the pair's points, the
  // right's after renumbering (reversed when right_renumbered).
  std::vector<int> left_rejected, right_rejected;
};

// One fold of the metric depth step's cross-validation: calibrated on the other folds'
// pairs, checked on this fold's consistent pairs (target unit).
struct MetricFold {
  int train_pairs = 0, test_pairs_checked = 0, test_distances = 0;
  double focal_scale = 1;                  // the step's scale on the training pairs
  double bias_without = 0, bias_with = 0;  // held-out mean neighbour-distance error
  double mae_without = 0, mae_with = 0;    // held-out mean absolute error
  double rms_without = 0, rms_with = 0;    // held-out RMS neighbour-distance error
  // Each checked held-out pair's neighbour-distance errors under the fold's rig without
  // and with the step (CheckNeighbourDistances).
  struct HeldOutPair {
    std::string left_file, right_file;
    double bias_without = 0, bias_with = 0, mae_without = 0, mae_with = 0;
  };
  std::vector<HeldOutPair> pairs;
};

struct MetricCrossValidation {
  std::vector<MetricFold> folds;  // empty: not cross-validated
  int folds_helped = 0;           // folds whose held-out |bias| is smaller with the step
  // Over every fold's held-out distances together.
  double bias_without = 0, bias_with = 0, mae_without = 0, mae_with = 0, rms_without = 0, rms_with = 0;
  bool helps = false;             // |bias| smaller with the step, pooled and in most folds
};

// One bootstrap resample of a stereo calibration that solved: how many times each pair
// (index into StereoCalibrationResult::pairs; 0 for the pairs not drawn and the unused
// ones) was drawn, both cameras' parameters (camera.h layout, after the metric step's
// first-order repeat), the rig and each pair's left board pose (meaningful where drawn).
// The projection uncertainty maps (calib/projection_uncertainty.h) use them.
struct StereoBootstrapResample {
  std::vector<int> pair_counts;
  std::array<double, kNumIntrinsics> left{}, right{};
  Rigid3 T_right_left;
  std::vector<Rigid3> T_left_target;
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
  // Each pair's board pose in the left camera: the joint solve's for the used pairs, the
  // left view's own best pose under the final left camera for the others.
  std::vector<Rigid3> T_left_target;
  // The resamples behind a bootstrap std dev (empty for the covariance method).
  std::vector<StereoBootstrapResample> bootstrap_resamples;
  int pairs_used = 0;
  int corners_rejected = 0;
  // Metric depth step: the focal-length scale applied (1: none), and, when the step ran
  // (metric_computed), the used pairs' mean neighbour-distance error before and after it
  // (NeighbourDistanceErrors, target unit; "after" is at the scale applied).
  double focal_scale = 1.0;
  bool metric_computed = false;
  double metric_bias_before = 0, metric_bias_after = 0;
  std::string metric_note;  // why the step was not applied, if it was not
  MetricCrossValidation metric_cv;  // the held-out evidence for the decision

  // Standard deviations (docs/uncertainty.md): `*_std_dev` by `std_dev_method` (the figures
  // the tool stands behind), `*_std_dev_covariance` from the covariance beside them. The rig:
  // its rotation vector's components (degrees), T (target unit) and the baseline |T|.
  // Meaningful only where the status is kEstimated.
  std::string std_dev_method;
  IntrinsicsStdDev left_std_dev, right_std_dev, left_std_dev_covariance, right_std_dev_covariance;
  Eigen::Vector3d rotation_std_deg = Eigen::Vector3d::Zero(), rotation_std_deg_covariance = Eigen::Vector3d::Zero();
  Eigen::Vector3d translation_std = Eigen::Vector3d::Zero(), translation_std_covariance = Eigen::Vector3d::Zero();
  double baseline_std = 0, baseline_std_covariance = 0;
  StdDevStatus rig_std_dev_status = StdDevStatus::kNotComputed;
  StdDevStatus rig_std_dev_covariance_status = StdDevStatus::kNotComputed;
  // Whether the final joint solve met its tolerances (solver_message says why not).
  bool converged = true;
  std::string solver_message;
  std::vector<std::string> warnings;  // over-parameterised, methods disagree, not converged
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

// Epipolar RMS (pixels in the right image) of a pair under a rig.
double EpipolarRms(const Camera& left, const Camera& right, const Rigid3& T_right_left,
                   const std::vector<Eigen::Vector2d>& left_points,
                   const std::vector<Eigen::Vector2d>& right_points);

Eigen::Matrix3d EssentialMatrix(const Rigid3& T_right_left);
Eigen::Matrix3d FundamentalMatrix(const Camera& left, const Camera& right, const Rigid3& T_right_left);

}  // namespace flexvi
