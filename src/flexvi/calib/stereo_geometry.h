// Triangulation with a calibrated rig, and the rig's built-in accuracy check: the
// distance between neighbouring target points, triangulated, against the nominal spacing.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "flexvi/calib/stereo_calibration.h"
#include "flexvi/target/pattern.h"

namespace flexvi {

struct StereoRig {
  Camera left, right;
  Rigid3 T_right_left;
};

// The point (left camera frame) seen at pixel `left_px` and `right_px`: linear
// triangulation of the undistorted rays (DLT on normalised coordinates). `epipolar_px`,
// if given, receives the right point's distance to its epipolar line.
Eigen::Vector3d Triangulate(const StereoRig& rig, const Eigen::Vector2d& left_px,
                            const Eigen::Vector2d& right_px, double* epipolar_px = nullptr);

// Whether the pixels see a point at a finite depth in front of both cameras, `point`
// being Triangulate's answer for them: finite, in front of each camera (z > 0 in its
// frame), and the two rays not parallel (at least 1e-9 rad apart, a millionth of a pixel
// at f = 1000 px). Zero disparity has no such point (Triangulate then returns whatever
// rounding makes of a point at infinity, z = 3.4e21), nor has negative disparity (the
// rays meet behind the cameras).
bool AtFiniteDepthInFront(const StereoRig& rig, const Eigen::Vector2d& left_px,
                          const Eigen::Vector2d& right_px, const Eigen::Vector3d& point);

// Neighbouring target points: every pair of points `spacing` apart (to 1e-6 of it), or
// without a spacing the smallest distance apart (for a chessboard or symmetric grid, along
// its rows and columns; for an AprilGrid, across the gaps between tags). The one
// implementation of the target's neighbours.
std::vector<std::pair<int, int>> TargetNeighbourPairs(const std::vector<Eigen::Vector3d>& object_points,
                                                      double spacing);
std::vector<std::pair<int, int>> TargetNeighbourPairs(const std::vector<Eigen::Vector3d>& object_points);
// The smallest distance between two of the points (1e300 for fewer than two).
double SmallestPointDistance(const std::vector<Eigen::Vector3d>& points);

// Whether the pair's right points, numbered from the other end, fit the rig better
// (smaller EpipolarRms): symmetric boards may be numbered from opposite ends by the two
// cameras' detections. The one test of it (CalibrateStereo, CheckNeighbourDistances).
bool RightNumberingReversed(const Camera& left, const Camera& right, const Rigid3& T_right_left,
                            const StereoPairObservations& pair);

// The stereo neighbour-distance error, the one definition that the metric depth step
// (CalibrateStereo) and `flexvi check stereo` (CheckNeighbourDistances) use
// (docs/conventions.md): for neighbours a, b with nominal vector n = X_b - X_a on the
// target, triangulate both points (Triangulate, left camera frame) and measure the
// triangulated vector along the target's own direction for it, taken from the one rigid
// board pose that explains both views (T_left_target):
//   error = (p_b - p_a) . (R_left_target n / |n|) - |n|   (target unit).
// Unlike the plain length |p_b - p_a| - |n|, this is not lengthened by triangulation
// noise across the direction (which biases the length by about var / (2 |n|)); the
// pose's rotation is fitted to all of the target's points, so its own error is tiny.
// One error per neighbour (a, b) of `neighbours`, in order.
std::vector<double> NeighbourDistanceErrors(const StereoRig& rig, const Rigid3& T_left_target,
                                            const std::vector<Eigen::Vector3d>& object_points,
                                            const std::vector<Eigen::Vector2d>& left_points,
                                            const std::vector<Eigen::Vector2d>& right_points,
                                            const std::vector<std::pair<int, int>>& neighbours);

// One checked pair's errors, and what its two views say about simultaneity: where each
// camera alone puts the target (PnP), compared through the rig. A difference d along the
// baseline b (the target moved between the exposures, or the rig is off there) makes the
// triangulated target about d / b too large or small: `predicted_bias`.
struct PairDistanceCheck {
  std::string left_file, right_file;
  double mean_error = 0, mean_abs_error = 0, max_abs_error = 0;  // target unit
  double rigid_rms_px = 0;
  double cameras_disagree_along_baseline = 0;  // target unit
  double predicted_bias = 0;                   // target unit
};

struct DistanceCheck {
  int pairs_checked = 0;
  std::vector<std::string> pairs_skipped;  // "file: reason"
  int distances = 0;
  double mean_error = 0;        // mean of (distance - spacing): the bias
  double std_error = 0;
  double mean_abs_error = 0;
  double max_abs_error = 0;
  std::vector<double> errors;   // every neighbour distance's error, target unit
  std::vector<PairDistanceCheck> pairs;  // the checked pairs, in order
};

// Triangulates every point of every pair and compares neighbour distances (along rows
// and columns) with the pattern's spacing (NeighbourDistanceErrors, along the axes of
// the pair's rigid board pose). Pairs that one rigid board pose cannot explain
// (RigidPairRms above `max_pair_rms_px`) are not simultaneous and are skipped (and listed).
DistanceCheck CheckNeighbourDistances(const StereoRig& rig, const Pattern& pattern,
                                      const std::vector<StereoPairObservations>& pairs,
                                      double max_pair_rms_px = 1.0);
// The same with the spacing taken from the pairs' object points.
DistanceCheck CheckNeighbourDistances(const StereoRig& rig, const std::vector<StereoPairObservations>& pairs,
                                      double max_pair_rms_px = 1.0);

}  // namespace flexvi

namespace flexvi {

// cv::stereoRectify's outputs (same conventions), as Eigen matrices.
struct StereoRectification {
  Eigen::Matrix3d R1, R2;
  Eigen::Matrix<double, 3, 4> P1, P2;
  Eigen::Matrix4d Q;
  std::array<int, 4> valid_left{}, valid_right{};  // x, y, width, height
};

// alpha: 0 keeps only valid pixels, 1 keeps every source pixel (cv::stereoRectify).
StereoRectification Rectify(const StereoRig& rig, double alpha = 0.0);

}  // namespace flexvi
