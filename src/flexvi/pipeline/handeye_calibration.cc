#include "flexvi/pipeline/handeye_calibration.h"

#include <set>

#include "flexvi/calib/stereo_calibration.h"
#include "flexvi/core/error.h"
#include "flexvi/experiments/handeye_outliers.h"
#include "flexvi/pipeline/image_sets.h"
#include "flexvi/calib/target_pose.h"

namespace flexvi {

HandEyeImagePoses CameraPosesFromImages(const Camera& camera, const Pattern& pattern,
                                        const std::vector<Detection>& detections,
                                        const std::vector<Rigid3>& T_base_flange, const std::string& robot_unit,
                                        const std::string& source, const std::string& camera_file) {
  Require(robot_unit == pattern.unit, "robot poses are in " + robot_unit + " but the pattern spacing in " +
                                          pattern.unit +
                                          ": give both in one unit (e.g. the pattern chessboard:9x7:20mm)");
  Require(!detections.empty(), "no images");
  RequireCameraFitsImages(camera, detections.front().width, detections.front().height, camera_file);
  Require(detections.size() == T_base_flange.size(),
          std::to_string(detections.size()) + " images but " + std::to_string(T_base_flange.size()) +
              " robot poses: they must match one to one, in sorted file order");
  HandEyeImagePoses out;
  out.camera = camera;
  out.poses.unit = robot_unit;
  out.poses.source = source;
  for (size_t i = 0; i < detections.size(); ++i) {
    if (!detections[i].found) {
      out.left_out.push_back(detections[i].file + ": " + detections[i].reason);
      continue;
    }
    const std::vector<Eigen::Vector3d> object = DetectedObjectPoints(pattern, detections[i]);  // by id: views may be partial
    out.poses.T_base_flange.push_back(T_base_flange[i]);
    out.poses.T_camera_target.push_back(SolveTargetPose(camera, object, detections[i].points));
    out.corners.push_back({object, detections[i].points});
  }
  Require(out.poses.T_base_flange.size() >= 3, "the target was found in fewer than 3 images; hand-eye needs 3 poses");
  return out;
}

void HandEyeCalibrationOptions::Check() const {
  handeye.Check();
  corner_refinement.Check();
}

std::string HandEyeCalibration::MethodName() const {
  return elimination.done ? elimination.solver : HandEyeMethodName(options.method);
}

HandEyeResult EliminateOutliersStage(const PoseSet& poses, const HandEyeOptions& o, const HandEyeResult& first,
                                     HandEyeOutlierSelection* selection) {
  HandEyeOutlierOptions eo;
  eo.handeye = o;
  eo.solver = IsMovementMethod(o.method) ? o.method : HandEyeMethod::kParkMartin;
  const auto e = EliminateHandEyeOutliers(poses, eo);
  HandEyeOutlierSelection& s = *selection;
  s.done = true;
  s.solver = HandEyeMethodName(eo.solver) + " on the movements kept by outlier elimination (precision)";
  s.threshold = e.optimal_threshold;
  s.var_sum_before = e.var_sum_before;
  s.poses_without_movements = e.poses_without_movements;
  std::set<std::pair<int, int>> kept;
  std::vector<char> involved(poses.T_base_flange.size(), 0);
  for (int k : e.kept_movements) {
    kept.insert(e.movement_pairs[k]);
    involved[e.movement_pairs[k].first] = involved[e.movement_pairs[k].second] = 1;
  }
  s.movements.assign(kept.begin(), kept.end());
  s.poses.clear();
  for (size_t i = 0; i < involved.size(); ++i)
    if (involved[i]) s.poses.push_back(static_cast<int>(i));
  // The result after elimination: its own diagnostics and std devs, no figure of the run before.
  HandEyeResult after;
  after.X = e.X_after;
  EvaluateHandEye(poses, o, &after);
  after.warnings = first.warnings;
  after.notes = first.notes;
  after.near_half_turn_movements = first.near_half_turn_movements;
  after.std_dev_covariance.reason = "not computed: outlier elimination solves in closed form (" +
                                    HandEyeMethodName(eo.solver) + "); std_dev (bootstrap) is its uncertainty";
  const auto G = RobotPoses(poses, o.setup);
  const auto& V = poses.T_camera_target;
  // Bootstrap over the poses, keeping the pairs elimination kept (resampled duplicates of a
  // pose give no movement); the threshold is held fixed, so the selection's own
  // variability is not in it.
  after.std_dev = BootstrapHandEye(G.size(), e.X_after, o, [&](const std::vector<size_t>& idx) {
    std::vector<Movement> mv;
    for (size_t a = 0; a < idx.size(); ++a)
      for (size_t b = a + 1; b < idx.size(); ++b)
        if (idx[a] != idx[b] && kept.count({static_cast<int>(idx[a]), static_cast<int>(idx[b])}))
          mv.push_back({static_cast<int>(idx[a]), static_cast<int>(idx[b]), G[idx[b]].Inverse() * G[idx[a]],
                        V[idx[b]] * V[idx[a]].Inverse()});
    const std::string degenerate = MotionDegeneracy(mv, o);
    Require(degenerate.empty(), degenerate);
    return SolveHandEye(G, V, mv, eo.solver, o.solver);
  });
  if (after.std_dev.available) after.std_dev.method += ", the kept movement pairs only, threshold held fixed";
  return after;
}

HandEyeResult RefineOnCornersStage(const PoseSet& poses, const HandEyeOptions& o, const HandEyeImagePoses& images,
                                   const HandEyeResult& start, const ReprojectionRefineOptions& refine_options,
                                   double* rms_px) {
  Require(images.corners.size() == poses.T_base_flange.size(), "one set of corners a pose is needed");
  HandEyeResult r = start;
  std::vector<Rigid3> g = poses.T_base_flange;
  if (o.setup == HandEyeSetup::kEyeToHand)
    for (auto& t : g) t = t.Inverse();
  ReprojectionRefineOptions ro = refine_options;
  ro.solver = o.solver;
  const auto refined = RefineHandEyeByReprojection(images.camera, g, images.corners, r.X, MeanPose(r.fixed_per_pose), ro);
  r.has_solver = true;
  r.converged = refined.converged;
  r.solver_termination = "corner refinement: " + refined.termination;
  r.solver_iterations = refined.iterations;
  if (!refined.converged)
    r.warnings.push_back("the corner refinement did not converge within " + std::to_string(o.solver.max_iterations) +
                         " iterations (" + refined.termination + ")");
  r.X = refined.X;
  if (rms_px) *rms_px = refined.rms_px;
  EvaluateHandEye(poses, o, &r);
  // std_dev: the same bootstrap over poses, each resample refined on its views' corners.
  const auto& V = poses.T_camera_target;
  r.std_dev = BootstrapHandEye(g.size(), refined.X, o, [&](const std::vector<size_t>& idx) {
    std::vector<Rigid3> gb, vb;
    std::vector<CornerObservations> views;
    for (size_t i : idx) {
      gb.push_back(g[i]);
      vb.push_back(V[i]);
      views.push_back(images.corners[i]);
    }
    const std::string degenerate = MotionDegeneracy(BuildMovements(gb, vb, o.pairs), o);
    Require(degenerate.empty(), degenerate);
    return RefineHandEyeByReprojection(images.camera, gb, views, refined.X, refined.C, ro).X;
  });
  if (r.std_dev.available) r.std_dev.method += ", each resample refined on its corners";
  r.std_dev_covariance = HandEyeStdDev();
  r.std_dev_covariance.reason = "not computed for the corner (reprojection) refinement";
  return r;
}

HandEyeCalibration RunHandEyeCalibration(const PoseSet& poses, const HandEyeCalibrationOptions& options,
                                         const HandEyeImagePoses* images) {
  options.Check();
  const HandEyeOptions& o = options.handeye;
  HandEyeCalibration out;
  out.options = o;
  out.num_poses = static_cast<int>(poses.T_base_flange.size());
  const bool eliminate = options.outliers == HandEyeOutliers::kPrecision;
  // With outlier elimination this run only checks the poses and collects their warnings;
  // the result and its std devs come from the elimination.
  HandEyeOptions first = o;
  if (eliminate) {
    first.bootstrap_samples = 0;
    if (!IsMovementMethod(first.method)) first.method = HandEyeMethod::kParkMartin;
  }
  out.result = CalibrateHandEye(poses, first);
  if (eliminate) out.result = EliminateOutliersStage(poses, o, out.result, &out.elimination);
  const bool corners = images && !images->corners.empty() && o.method == HandEyeMethod::kRefined;
  if (corners && eliminate)
    out.notes.push_back("the corner refinement is not run after outlier elimination: X is the elimination's");
  if (corners && !eliminate) {
    out.result = RefineOnCornersStage(poses, o, *images, out.result, options.corner_refinement,
                                      &out.reprojection_rms_px);
    out.notes.push_back("refined on the corners' reprojection error: RMS " + std::to_string(out.reprojection_rms_px) +
                        " px");
  }
  return out;
}

}  // namespace flexvi
