// The uncertainty of a calibrated camera's projection over the image, at a chosen
// distance, as mrcal's show-projection-uncertainty computes it: the camera frame is only
// known through the boards, so a point at distance d along a pixel's ray is carried out
// of the camera into each board's frame (under the calibration's board poses), back into
// the camera under a perturbed calibration's poses (the mean over the boards), and
// projected through the perturbed intrinsics. The spread of that pixel is the map.
//
// Perturbed calibrations come from the bootstrap's resamples (each resample's intrinsics
// and board poses: the spread is empirical) or, for the covariance method, from the joint
// covariance sigma^2 (J^T J)^-1 of the intrinsics, the bow and every board pose, propagated
// to first order. At infinity only the boards' rotations carry the ray.
//
//   D. Kogan, mrcal: "Projection uncertainty", https://mrcal.secretsauce.net/uncertainty.html
#pragma once

#include <string>
#include <vector>

#include "flexvi/calib/mono_calibration.h"
#include "flexvi/calib/stereo_calibration.h"

namespace flexvi {

struct ProjectionUncertaintyOptions {
  int grid_columns = 20;          // cells across the image; rows follow its aspect ratio
  bool at_boards_distance = true; // a map at the boards' median distance from the camera
  bool at_infinity = true;        // a map for points at infinity
  std::vector<double> distances;  // further distances (target unit, > 0), e.g. the user's
  void Check() const;
};

// One map: the worst-direction standard deviation (pixels: the square root of the 2 x 2
// covariance's larger eigenvalue) of the projection of the point at `distance` (Euclidean,
// from the camera centre, target unit) along the ray of each cell centre.
struct ProjectionUncertaintyMap {
  std::string label;            // "boards' median distance", "infinity", "requested"
  bool at_infinity = false;
  double distance = 0;          // target unit; meaningless at infinity
  int cols = 0, rows = 0;
  // Row-major, rows x cols; NaN where the cell's pixel does not unproject (outside the
  // region where the distortion is invertible).
  std::vector<double> std_dev_px;
};

struct ProjectionUncertainty {
  bool computed = false;
  std::string reason;           // why there are no maps, when not computed
  std::string method;           // how the maps were computed
  std::vector<ProjectionUncertaintyMap> maps;
};

// A camera seen through boards: its model and the pose of each board (camera <- board).
// A perturbed copy has weights per board (0: the board is absent, as from a resample).
struct CalibrationThroughBoards {
  Camera camera;
  std::vector<Rigid3> T_camera_board;
  std::vector<double> weights;  // empty: all 1
};

// How a perturbed calibration's boards carry a point of the base calibration's camera
// frame: the weighted mean over the boards present in `perturbed` of
// T_perturbed_board * T_base_board^-1, an affine map (not a rigid motion: a mean of them).
// A point p goes to `linear * p + offset`, a direction only through `linear`.
struct MeanBoardMotion {
  Eigen::Matrix3d linear;
  Eigen::Vector3d offset;
};
MeanBoardMotion MeanMotionThroughBoards(const CalibrationThroughBoards& base,
                                        const CalibrationThroughBoards& perturbed);

// The pixel a perturbed calibration projects the point `p_camera` of the calibration `base`
// to, carried through the boards (mean over the boards present in `perturbed`, weighted);
// with `at_infinity` p_camera is a direction and only the rotations carry it.
Eigen::Vector2d ProjectThroughBoards(const Camera& perturbed, const MeanBoardMotion& motion,
                                     const Eigen::Vector3d& p_camera, bool at_infinity);
Eigen::Vector2d ProjectThroughBoards(const CalibrationThroughBoards& base, const CalibrationThroughBoards& perturbed,
                                     const Eigen::Vector3d& p_camera, bool at_infinity);

// The map of `base` from perturbed calibrations (their sample covariance, n - 1, per cell).
ProjectionUncertaintyMap EmpiricalProjectionUncertainty(const CalibrationThroughBoards& base,
                                                        const std::vector<CalibrationThroughBoards>& samples,
                                                        double distance, bool at_infinity, int cols, int rows);

// The maps of a camera calibration (`views` and `options` as given to CalibrateCamera),
// by its std_dev method: from `result.bootstrap_resamples`, or from the joint covariance.
// Not computed (with the reason) when the std devs were not, or the data do not determine
// the model.
ProjectionUncertainty CameraProjectionUncertainty(const MonoCalibrationResult& result,
                                                  const std::vector<ViewObservations>& views,
                                                  const MonoCalibrationOptions& options,
                                                  const ProjectionUncertaintyOptions& map_options);

// The maps of each camera of a rig from the bootstrap's resamples: a camera's boards are
// the used pairs' (the right camera sees them through the rig: T_right_left T_left_target).
// `pairs` (the target's points) give the board's centre. Not computed, with the reason,
// for the covariance method (the joint covariance is not carried to the pixels for rigs).
void StereoProjectionUncertainty(const StereoCalibrationResult& result,
                                 const std::vector<StereoPairObservations>& pairs,
                                 const ProjectionUncertaintyOptions& map_options, ProjectionUncertainty* left,
                                 ProjectionUncertainty* right);

// The median distance from the camera centre to the board's centre over the poses.
double MedianBoardDistance(const std::vector<Rigid3>& T_camera_board, const Eigen::Vector3d& board_centre);

}  // namespace flexvi
