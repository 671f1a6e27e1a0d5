// A hand-eye calibration as the command line and the Python module run it: camera poses
// from images paired with robot poses (PnP with the camera's intrinsics), the chosen
// method, optional outlier elimination by precision assessment, and, with images and the
// refined method, the refinement on the corners' reprojection error, each with its std
// devs. One implementation for every caller.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "flexvi/camera/camera.h"
#include "flexvi/handeye/calibrate_handeye.h"
#include "flexvi/handeye/reprojection_refine.h"
#include "flexvi/target/detect.h"

namespace flexvi {

// Camera poses found in images, paired with the robot poses.
struct HandEyeImagePoses {
  PoseSet poses;                            // the poses whose image shows the target
  Camera camera;
  std::vector<CornerObservations> corners;  // one per pose kept, the target's corners
  std::vector<std::string> left_out;        // "file: reason": images without the target
};

// Pairs detections[i] with T_base_flange[i] (sorted file order), one to one; an image
// without the target drops its robot pose too (listed in `left_out`). Camera poses by
// SolveTargetPose. Throws flexvi::Error when the counts differ, the units differ
// (`robot_unit` against the pattern's), the camera (from `camera_file`) does not fit the images, or fewer than
// 3 poses remain.
HandEyeImagePoses CameraPosesFromImages(const Camera& camera, const Pattern& pattern,
                                        const std::vector<Detection>& detections,
                                        const std::vector<Rigid3>& T_base_flange, const std::string& robot_unit,
                                        const std::string& source, const std::string& camera_file = "given");

enum class HandEyeOutliers {
  kNone,
  kPrecision,  // outlier elimination by precision assessment (experiments/handeye_outliers.h)
};

struct HandEyeCalibrationOptions {
  HandEyeOptions handeye;                     // method, pairs, setup, bootstrap, ...
  HandEyeOutliers outliers = HandEyeOutliers::kNone;
  ReprojectionRefineOptions corner_refinement;  // with images; its solver is handeye.solver
  void Check() const;
};

// What outlier elimination kept.
struct HandEyeOutlierSelection {
  bool done = false;
  std::string solver;   // the method and what it solved on
  double threshold = 0; // pose unit
  std::vector<std::pair<int, int>> movements;  // kept (i, j), sorted
  std::vector<int> poses;                      // poses some kept movement involves
  std::vector<int> poses_without_movements;
  double var_sum_before = 0;                   // over every pose, all movements
};

struct HandEyeCalibration {
  HandEyeResult result;
  HandEyeOptions options;              // as given
  HandEyeOutlierSelection elimination; // done only with HandEyeOutliers::kPrecision
  int num_poses = 0;
  double reprojection_rms_px = -1;     // the corner refinement's RMS; < 0: not run
  std::vector<std::string> notes;      // for the user (not problems; those are in result.warnings)
  std::string MethodName() const;      // the method, or the elimination's solver
};

// Solves `poses` as `options` say. `images`, when given (its poses are `poses`), lets the
// refined method refine on the corners' reprojection error instead of pose consistency
// (not after outlier elimination, whose X is the result then; a note says so).
HandEyeCalibration RunHandEyeCalibration(const PoseSet& poses, const HandEyeCalibrationOptions& options,
                                         const HandEyeImagePoses* images = nullptr);

// The stages of RunHandEyeCalibration, each usable alone. Outlier elimination: X from the
// movements it keeps (the method when it is a movement method, else Park-Martin), its
// diagnostics and a bootstrap over the poses with the kept pairs only. `first` is the
// plain calibration whose warnings and notes carry over.
HandEyeResult EliminateOutliersStage(const PoseSet& poses, const HandEyeOptions& options,
                                     const HandEyeResult& first, HandEyeOutlierSelection* selection);
// The refinement on the corners, with its bootstrap; `start` is the pose-based result.
HandEyeResult RefineOnCornersStage(const PoseSet& poses, const HandEyeOptions& options,
                                   const HandEyeImagePoses& images, const HandEyeResult& start,
                                   const ReprojectionRefineOptions& refine_options, double* rms_px);

}  // namespace flexvi
