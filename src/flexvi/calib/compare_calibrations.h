// How two calibrations differ where it matters: in the pixels they project to.
//
// Two calibrations of one camera (from two halves of the images, or a month apart) place
// the camera's frame a little differently: a small rotation of the frame trades with the
// principal point and the distortion, and their parameters differ even where their
// projections agree. As mrcal's show-projection-diff does, the comparison therefore
// (1) takes a grid of pixels over the image, unprojects each with both cameras to a ray in
// its own frame, (2) fits the rotation R_b_a that best aligns A's rays with B's (least
// squares on the unit rays, Kabsch's closed form), and (3) reports, per pixel q, the
// distance between q and B's projection of A's ray rotated into B's frame,
// |project_B(R_b_a unproject_A(q)) - q|. What remains is the difference no rotation of
// the camera explains. Points at infinity are assumed: a translation between the frames is
// not fitted (mrcal fits one too for points at a finite distance).
//
//   D. Kogan, mrcal: "Projection differences", https://mrcal.secretsauce.net/differencing.html
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "flexvi/calib/stereo_geometry.h"
#include "flexvi/camera/camera.h"

namespace flexvi {

struct CameraCompareOptions {
  int grid_columns = 40;        // pixels across the image compared (rows follow the aspect)
  // The rotation is fitted on the grid pixels within this distance (pixels) of the image
  // centre; 0: on the whole image. mrcal's default focuses on the centre, where both
  // calibrations have data; the whole image also weighs the extrapolated corners.
  double fit_radius_px = 0;
  bool fit_rotation = true;     // false: compare with the frames as given
  void Check() const;
};

struct ProjectionDifference {
  int cols = 0, rows = 0;
  std::vector<Eigen::Vector2d> pixels;  // the grid, row-major
  std::vector<double> difference_px;    // per grid pixel, NaN where a camera cannot unproject it
  Eigen::Matrix3d R_b_a = Eigen::Matrix3d::Identity();  // fitted (with the frames' given rotation)
  double rotation_deg = 0;              // angle of the fitted rotation beyond the given one
  double mean_px = 0, median_px = 0, max_px = 0, rms_px = 0;
  // The same without fitting the rotation (frames as given).
  double mean_px_uncompensated = 0, max_px_uncompensated = 0;
  int pixels_compared = 0;
};

// The projection difference of cameras `a` and `b` (one image size). `R_b_a_given` is a
// known rotation from A's frame to B's (identity for two calibrations of one camera; the
// rigs' rotations for the right cameras of two rigs); the fitted rotation is found beyond
// it. Throws flexvi::Error when the image sizes differ or too few pixels unproject.
ProjectionDifference CompareCameras(const Camera& a, const Camera& b, const CameraCompareOptions& options,
                                    const Eigen::Matrix3d& R_b_a_given = Eigen::Matrix3d::Identity());
// The same at the given pixels instead of the grid (e.g. the corners two calibrations both
// observed: calib/cross_validation.h); the rotation is fitted on them (within the fit
// radius), `cols` and `rows` are 0. grid_columns is not used.
ProjectionDifference CompareCamerasAt(const Camera& a, const Camera& b, const std::vector<Eigen::Vector2d>& pixels,
                                      const CameraCompareOptions& options,
                                      const Eigen::Matrix3d& R_b_a_given = Eigen::Matrix3d::Identity());

struct StereoDifference {
  double baseline_a = 0, baseline_b = 0;   // |T| (the rigs' unit)
  double rotation_deg = 0;                 // angle of R_b R_a^T (the right camera's orientation)
  double translation_direction_deg = 0;    // angle between T_a and T_b
  Eigen::Vector3d translation_difference = Eigen::Vector3d::Zero();  // T_b - T_a
  ProjectionDifference left, right;        // each camera; the right one in the left frame
  // Rectification: per left/right grid pixel, the rectified pixel under rig B minus under
  // rig A; vertical offsets misalign the epipolar lines of a stereo matcher.
  double rectified_mean_px = 0, rectified_max_px = 0;        // |d| over both images
  double rectified_mean_abs_dy_px = 0, rectified_max_abs_dy_px = 0;
  std::vector<Eigen::Vector2d> rectified_left_shift, rectified_right_shift;  // on left.pixels, right.pixels
};

// Compares two rigs: baselines, the rigs' rotations, each camera's projection (the left
// ones as CompareCameras; the right ones with the rigs' rotations given, the residual
// rotation fitted) and the rectifications (cv::stereoRectify's, alpha 0).
StereoDifference CompareStereoRigs(const StereoRig& a, const StereoRig& b, const CameraCompareOptions& options);

}  // namespace flexvi
