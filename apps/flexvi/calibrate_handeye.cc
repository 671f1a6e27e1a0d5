// flexvi calibrate handeye: the camera-robot transform from matched poses (or from images
// of a target and the robot's poses), with the diagnostics of how well it fits.
#include <iostream>
#include <memory>
#include <set>

#include <Eigen/Core>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include "common.h"
#include "flexvi/report/report.h"
#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/finite_check.h"
#include "flexvi/core/output_set.h"
#include "flexvi/experiments/handeye_outliers.h"
#include "flexvi/handeye/calibrate_handeye.h"
#include "flexvi/handeye/reprojection_refine.h"
#include "flexvi/io/camera_yaml.h"

namespace flexvi::app {

namespace {

struct HandEyeArgs {
  std::string poses;
  DetectionArgs detection;  // image input
  std::string camera;
  std::string robot_poses;
  std::string method = "refined";
  std::string pairs = "all";
  std::string setup = "eye-in-hand";
  std::string output;
  std::string report;
  bool json = false;
  bool allow_degenerate = false;
  std::string outliers = "none";  // none | precision
  int bootstrap = 200;
  uint64_t seed = 1;
};

// Camera poses from images: PnP with the camera's intrinsics, paired with robot poses in
// file order. Images without the target drop their robot pose too.
struct ImagePoses {
  PoseSet poses;
  Camera camera;
  std::vector<CornerObservations> corners;
};

ImagePoses PosesFromImages(const HandEyeArgs& a) {
  Require(!a.camera.empty() && !a.robot_poses.empty(),
          "image input needs --camera (intrinsics) and --robot-poses (JSON with T_base_flange)");
  const Camera camera = ReadOpenCVCamera(a.camera);
  const Pattern pattern = Pattern::Parse(a.detection.pattern);
  std::string unit;
  const auto robot = LoadRobotPoses(a.robot_poses, &unit);
  Require(unit == pattern.unit, "robot poses are in " + unit + " but the pattern spacing in " +
                                    pattern.unit + ": give both in one unit (e.g. --pattern chessboard:9x7:20mm)");
  const auto detections = DetectAll(a.detection, pattern);
  RequireCameraFitsImages(camera, detections.front().width, detections.front().height, a.camera);
  Require(detections.size() == robot.size(),
          std::to_string(detections.size()) + " images but " + std::to_string(robot.size()) +
              " robot poses: they must match one to one, in sorted file order");
  cv::Mat k;
  cv::eigen2cv(Eigen::Matrix3d(camera.CameraMatrix()), k);
  std::vector<cv::Point3d> obj;
  for (const auto& p : pattern.Points()) obj.emplace_back(p.x(), p.y(), p.z());
  ImagePoses result;
  result.camera = camera;
  PoseSet& out = result.poses;
  out.unit = unit;
  out.source = a.detection.images;
  for (size_t i = 0; i < detections.size(); ++i) {
    if (!detections[i].found) {
      Info(detections[i].file + ": " + detections[i].reason + "; its robot pose is left out");
      continue;
    }
    std::vector<cv::Point2d> img;
    for (const auto& p : detections[i].points) img.emplace_back(p.x(), p.y());
    cv::Vec3d rvec, tvec;
    cv::solvePnP(obj, img, k, camera.Distortion(), rvec, tvec, false, cv::SOLVEPNP_IPPE);
    cv::solvePnP(obj, img, k, camera.Distortion(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
    out.T_base_flange.push_back(robot[i]);
    result.corners.push_back({pattern.Points(), detections[i].points});
    out.T_camera_target.push_back(Rigid3::FromAxisAngle(Eigen::Vector3d(rvec[0], rvec[1], rvec[2]),
                                                        Eigen::Vector3d(tvec[0], tvec[1], tvec[2])));
  }
  Require(out.T_base_flange.size() >= 3, "the target was found in fewer than 3 images; hand-eye needs 3 poses");
  return result;
}

nlohmann::json StdDevJson(const HandEyeStdDev& s) {
  if (!s.available) return nullptr;
  return {{"translation", {s.translation.x(), s.translation.y(), s.translation.z()}},
          {"rotation_deg", {s.rotation_deg.x(), s.rotation_deg.y(), s.rotation_deg.z()}}};
}

std::string StdDevFrame(const HandEyeResult& r) {
  return "rotation: X = Exp(d) X_hat, d about the " + r.x_parent + " frame's axes, degrees; translation along the " +
         r.x_parent + " frame's axes, " + r.unit;
}

// What outlier elimination kept, for the output.
struct Elimination {
  bool done = false;
  std::string solver;
  double threshold = 0;
  std::vector<std::pair<int, int>> movements;
  std::vector<int> poses, poses_without_movements;
  double var_sum_before = 0;
};

nlohmann::json ResultJson(const HandEyeResult& r, const HandEyeOptions& o, const Elimination& e) {
  using nlohmann::json;
  const double deg = 180.0 / M_PI;
  json movements = json::array();
  for (const auto& m : r.movements)
    movements.push_back({{"i", m.i}, {"j", m.j}, {"translation", m.translation}, {"rotation_deg", m.rotation_deg}});
  json per_pose = json::array();
  for (const auto& c : r.fixed_per_pose)
    per_pose.push_back({{"translation", {c.translation().x(), c.translation().y(), c.translation().z()}}});
  const Eigen::Vector4d q = r.X.QuaternionXyzw();
  const Eigen::Vector3d rpy = r.X.RollPitchYaw() * deg;
  json j = {{r.x_name, MatrixJson(r.X.Matrix())},
            {"matrix_layout", "4x4 row-major, " + r.x_name + " maps " +
                                  (o.setup == HandEyeSetup::kEyeInHand ? "camera to flange" : "camera to base") +
                                  " coordinates"},
            {"translation", {r.X.translation().x(), r.X.translation().y(), r.X.translation().z()}},
            {"quaternion_xyzw", {q[0], q[1], q[2], q[3]}},
            {"roll_pitch_yaw_deg", {rpy[0], rpy[1], rpy[2]}},
            {"unit", r.unit},
            {"method", e.done ? e.solver : HandEyeMethodName(o.method)},
            {"pairs", o.pairs == PairMode::kAll ? "all" : "consecutive"},
            {"setup", o.setup == HandEyeSetup::kEyeInHand ? "eye-in-hand" : "eye-to-hand"},
            {"std_dev", StdDevJson(r.std_dev)},
            {"std_dev_method", r.std_dev.available ? json(r.std_dev.method) : json(nullptr)},
            {"std_dev_covariance", StdDevJson(r.std_dev_covariance)},
            {"std_dev_covariance_method",
             r.std_dev_covariance.available ? json(r.std_dev_covariance.method) : json(nullptr)},
            {"std_dev_frame", StdDevFrame(r)},
            {"precision_of", r.fixed_name},
            {"translation_variance", {r.translation_variance.x(), r.translation_variance.y(), r.translation_variance.z()}},
            {"translation_variance_sum", r.translation_variance_sum},
            {"rotation_spread_deg", r.rotation_spread_deg},
            {"near_half_turn_movements", r.near_half_turn_movements},
            {"movements", movements},
            {"per_pose_" + r.fixed_name, per_pose},
            {"warnings", r.warnings},
            {"notes", r.notes}};
  if (!r.std_dev.available) j["std_dev_reason"] = r.std_dev.reason;
  if (!r.std_dev_covariance.available) j["std_dev_covariance_reason"] = r.std_dev_covariance.reason;
  if (r.has_solver)
    j["solver"] = {{"converged", r.converged}, {"iterations", r.solver_iterations}, {"termination", r.solver_termination}};
  else
    j["solver"] = nullptr, j["solver_reason"] = "closed form: no iterative solver";
  if (e.done) {
    json kept = json::array();
    for (const auto& [i, jj] : e.movements) kept.push_back({i, jj});
    j["outlier_elimination"] = {{"method", "precision: dist_i threshold minimising Var_sum over every pose"},
                                {"threshold", e.threshold},
                                {"movements_kept", kept},
                                {"poses_kept", e.poses},
                                {"poses_without_kept_movements", e.poses_without_movements},
                                {"var_sum_before", e.var_sum_before},
                                {"var_sum_after", r.translation_variance_sum}};
  }
  return j;
}

void WriteStdDevYaml(cv::FileStorage& fs, const std::string& key, const HandEyeStdDev& s) {
  if (!s.available) {
    fs << key + "_reason" << s.reason;
    return;
  }
  fs << key << "{";
  fs << "translation" << cv::Mat(std::vector<double>{s.translation.x(), s.translation.y(), s.translation.z()}, true);
  fs << "rotation_deg" << cv::Mat(std::vector<double>{s.rotation_deg.x(), s.rotation_deg.y(), s.rotation_deg.z()}, true);
  fs << "}";
  fs << key + "_method" << s.method;
}

std::string ResultYaml(const HandEyeResult& r, const HandEyeOptions& o, const Elimination& e) {
  cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  cv::Mat m;
  cv::eigen2cv(Eigen::Matrix4d(r.X.Matrix()), m);
  fs << r.x_name << m;
  const Eigen::Vector4d q = r.X.QuaternionXyzw();
  const Eigen::Vector3d rpy = r.X.RollPitchYaw() * (180.0 / M_PI);
  fs << "translation" << cv::Mat(std::vector<double>{r.X.translation().x(), r.X.translation().y(), r.X.translation().z()}, true);
  fs << "quaternion_xyzw" << cv::Mat(std::vector<double>{q[0], q[1], q[2], q[3]}, true);
  fs << "roll_pitch_yaw_deg" << cv::Mat(std::vector<double>{rpy[0], rpy[1], rpy[2]}, true);
  fs << "unit" << r.unit;
  fs << "method" << (e.done ? e.solver : HandEyeMethodName(o.method));
  fs << "setup" << (o.setup == HandEyeSetup::kEyeInHand ? "eye-in-hand" : "eye-to-hand");
  WriteStdDevYaml(fs, "std_dev", r.std_dev);
  WriteStdDevYaml(fs, "std_dev_covariance", r.std_dev_covariance);
  fs << "std_dev_frame" << StdDevFrame(r);
  if (r.has_solver) fs << "solver_converged" << static_cast<int>(r.converged);
  fs << "translation_variance" << cv::Mat(std::vector<double>{r.translation_variance.x(), r.translation_variance.y(), r.translation_variance.z()}, true);
  fs << "translation_variance_sum" << r.translation_variance_sum;
  fs << "rotation_spread_deg" << r.rotation_spread_deg;
  if (e.done) {
    fs << "outlier_elimination_threshold" << e.threshold;
    fs << "outlier_elimination_poses_kept" << cv::Mat(e.poses, true);
    fs << "outlier_elimination_movements_kept" << static_cast<int>(e.movements.size());
    fs << "outlier_elimination_var_sum_before" << e.var_sum_before;
  }
  fs << "warnings" << "[";
  for (const auto& w : r.warnings) fs << w;
  fs << "]";
  return fs.releaseAndGetString();
}

std::string StdDevText(const HandEyeStdDev& s) {
  if (!s.available) return "absent: " + s.reason;
  char buf[256];
  std::snprintf(buf, sizeof(buf), "translation %.4g %.4g %.4g, rotation %.4g %.4g %.4g deg", s.translation.x(),
                s.translation.y(), s.translation.z(), s.rotation_deg.x(), s.rotation_deg.y(), s.rotation_deg.z());
  return buf;
}

void Run(const HandEyeArgs& a) {
  OutputSet outputs;
  outputs.AddFile(a.output);
  if (!a.report.empty()) outputs.AddFile(a.report);
  HandEyeOptions o;
  o.method = ParseHandEyeMethod(a.method);
  o.pairs = a.pairs == "all" ? PairMode::kAll : PairMode::kConsecutive;
  o.setup = a.setup == "eye-in-hand" ? HandEyeSetup::kEyeInHand : HandEyeSetup::kEyeToHand;
  o.allow_degenerate = a.allow_degenerate;
  o.bootstrap_samples = a.bootstrap;
  o.seed = a.seed;
  Require(a.poses.empty() != a.detection.images.empty(),
          "give either --poses FILE or --images GLOB with --camera and --robot-poses");
  ImagePoses from_images;
  if (a.poses.empty()) from_images = PosesFromImages(a);
  const PoseSet poses = a.poses.empty() ? from_images.poses : LoadPoseSet(a.poses);
  // With outlier elimination this run only checks the poses and collects their warnings;
  // the result and its std devs come from the elimination below.
  HandEyeOptions first = o;
  if (a.outliers == "precision") {
    first.bootstrap_samples = 0;
    if (!IsMovementMethod(first.method)) first.method = HandEyeMethod::kParkMartin;
  }
  HandEyeResult r = CalibrateHandEye(poses, first);
  Elimination elim;
  if (a.outliers == "precision") {
    // Outlier elimination by precision assessment: X from the movements it keeps, with a
    // movement solver (the chosen method when it is one, else Park-Martin).
    HandEyeOutlierOptions eo;
    eo.handeye = o;
    eo.solver = IsMovementMethod(o.method) ? o.method : HandEyeMethod::kParkMartin;
    const auto e = EliminateHandEyeOutliers(poses, eo);
    elim.done = true;
    elim.solver = HandEyeMethodName(eo.solver) + " on the movements kept by outlier elimination (precision)";
    elim.threshold = e.optimal_threshold;
    elim.var_sum_before = e.var_sum_before;
    elim.poses_without_movements = e.poses_without_movements;
    std::set<std::pair<int, int>> kept;
    std::vector<char> involved(poses.T_base_flange.size(), 0);
    for (int k : e.kept_movements) {
      kept.insert(e.movement_pairs[k]);
      involved[e.movement_pairs[k].first] = involved[e.movement_pairs[k].second] = 1;
    }
    elim.movements.assign(kept.begin(), kept.end());
    for (size_t i = 0; i < involved.size(); ++i)
      if (involved[i]) elim.poses.push_back(static_cast<int>(i));
    // The result after elimination: its own diagnostics and std devs, no figure of the run before.
    HandEyeResult after;
    after.X = e.X_after;
    EvaluateHandEye(poses, o, &after);
    after.warnings = r.warnings;
    after.notes = r.notes;
    after.near_half_turn_movements = r.near_half_turn_movements;
    after.std_dev_covariance.reason = "not computed: outlier elimination solves in closed form (" +
                                      HandEyeMethodName(eo.solver) + "); std_dev (bootstrap) is its uncertainty";
    const auto G = RobotPoses(poses, o.setup);
    const auto& V = poses.T_camera_target;
    // Bootstrap over the poses, keeping the pairs elimination kept (resampled duplicates of a
    // pose give no movement); the threshold is held fixed, so the selection's own
    // variability is not in it.
    after.std_dev = BootstrapHandEye(G.size(), e.X_after, o, [&](const std::vector<size_t>& idx) {
      std::vector<Movement> mv;
      for (size_t a1 = 0; a1 < idx.size(); ++a1)
        for (size_t b1 = a1 + 1; b1 < idx.size(); ++b1)
          if (idx[a1] != idx[b1] && kept.count({static_cast<int>(idx[a1]), static_cast<int>(idx[b1])}))
            mv.push_back({static_cast<int>(idx[a1]), static_cast<int>(idx[b1]), G[idx[b1]].Inverse() * G[idx[a1]],
                          V[idx[b1]] * V[idx[a1]].Inverse()});
      const std::string degenerate = MotionDegeneracy(mv, o);
      Require(degenerate.empty(), degenerate);
      return SolveHandEye(G, V, mv, eo.solver, o.solver);
    });
    if (after.std_dev.available)
      after.std_dev.method += ", the kept movement pairs only, threshold held fixed";
    r = after;
  }
  double reprojection_rms = -1;
  if (!from_images.corners.empty() && o.method == HandEyeMethod::kRefined && elim.done)
    Info("the corner refinement is not run after outlier elimination: X is the elimination's");
  if (!from_images.corners.empty() && o.method == HandEyeMethod::kRefined && !elim.done) {
    // With images, the refinement minimises the corners' reprojection error instead.
    std::vector<Rigid3> g = poses.T_base_flange;
    if (o.setup == HandEyeSetup::kEyeToHand)
      for (auto& t : g) t = t.Inverse();
    ReprojectionRefineOptions ro;
    ro.solver = o.solver;
    const auto refined = RefineHandEyeByReprojection(from_images.camera, g, from_images.corners, r.X,
                                                     MeanPose(r.fixed_per_pose), ro);
    r.has_solver = true;
    r.converged = refined.converged;
    r.solver_termination = "corner refinement: " + refined.termination;
    r.solver_iterations = refined.iterations;
    if (!refined.converged)
      r.warnings.push_back("the corner refinement did not converge within " + std::to_string(o.solver.max_iterations) +
                           " iterations (" + refined.termination + ")");
    r.X = refined.X;
    reprojection_rms = refined.rms_px;
    EvaluateHandEye(poses, o, &r);
    // std_dev: the same bootstrap over poses, each resample refined on its views' corners.
    const auto& V = poses.T_camera_target;
    r.std_dev = BootstrapHandEye(g.size(), refined.X, o, [&](const std::vector<size_t>& idx) {
      std::vector<Rigid3> gb, vb;
      std::vector<CornerObservations> views;
      for (size_t i : idx) {
        gb.push_back(g[i]);
        vb.push_back(V[i]);
        views.push_back(from_images.corners[i]);
      }
      const std::string degenerate = MotionDegeneracy(BuildMovements(gb, vb, o.pairs), o);
      Require(degenerate.empty(), degenerate);
      return RefineHandEyeByReprojection(from_images.camera, gb, views, refined.X, refined.C, ro).X;
    });
    if (r.std_dev.available) r.std_dev.method += ", each resample refined on its corners";
    r.std_dev_covariance = HandEyeStdDev();
    r.std_dev_covariance.reason = "not computed for the corner (reprojection) refinement";
    Info("refined on the corners' reprojection error: RMS " + std::to_string(refined.rms_px) + " px");
  }
  for (const auto& w : r.warnings) Info("warning: " + w);
  outputs.Write(a.output, ResultYaml(r, o, elim));
  auto j = ResultJson(r, o, elim);
  if (reprojection_rms >= 0) j["reprojection_rms_px"] = reprojection_rms;
  AddHandEyeReportData(poses.T_base_flange, &j);
  // The JSON is built, and checked, before any file is committed.
  const std::string json_text = a.json ? FiniteJsonText(j) : std::string();
  if (!a.report.empty()) outputs.Write(a.report, ReportHtml(j, ReportOptions()));
  outputs.Commit();
  if (a.json) {
    std::cout << json_text << "\n";
    return;
  }
  const Eigen::Matrix4d m = r.X.Matrix();
  if (elim.done) {
    std::string list;
    for (int i : elim.poses) list += (list.empty() ? "" : " ") + std::to_string(i);
    std::printf("%s (%s, outlier elimination at threshold %.4g %s: %zu of %zu movements kept, over %zu of %zu poses: %s; "
                "method %s):\n",
                r.x_name.c_str(), r.unit.c_str(), elim.threshold, r.unit.c_str(), elim.movements.size(),
                r.movements.size(), elim.poses.size(), poses.T_base_flange.size(), list.c_str(), elim.solver.c_str());
    std::string pairs;
    for (const auto& [i, j] : elim.movements) pairs += " " + std::to_string(i) + "-" + std::to_string(j);
    std::printf("movements kept:%s\n", pairs.c_str());
  } else {
    std::printf("%s (%s, %zu poses, %zu movements, method %s):\n", r.x_name.c_str(), r.unit.c_str(),
                poses.T_base_flange.size(), r.movements.size(), HandEyeMethodName(o.method).c_str());
  }
  for (int i = 0; i < 4; ++i) std::printf("  %12.6f %12.6f %12.6f %12.4f\n", m(i, 0), m(i, 1), m(i, 2), m(i, 3));
  std::printf("%s translation variance %.4f %.4f %.4f, sum %.4f %s^2; rotation spread %.4f deg\n",
              r.fixed_name.c_str(), r.translation_variance.x(), r.translation_variance.y(),
              r.translation_variance.z(), r.translation_variance_sum, r.unit.c_str(), r.rotation_spread_deg);
  if (elim.done)
    std::printf("Var_sum over all %zu poses: %.4f %s^2 before elimination, %.4f after\n", poses.T_base_flange.size(),
                elim.var_sum_before, r.unit.c_str(), r.translation_variance_sum);
  std::printf("std dev (%s): %s\n", r.std_dev.available ? r.std_dev.method.c_str() : "bootstrap",
              StdDevText(r.std_dev).c_str());
  std::printf("std dev (covariance): %s\n", StdDevText(r.std_dev_covariance).c_str());
  std::printf("  (%s)\n", StdDevFrame(r).c_str());
  std::printf("written %s\n", a.output.c_str());
}

}  // namespace

void AddCalibrateHandEye(CLI::App* calibrate) {
  auto args = std::make_shared<HandEyeArgs>();
  auto* cmd = calibrate->add_subcommand("handeye", "camera-robot transform (AX = XB)");
  cmd->add_option("--poses", args->poses, "pose file: JSON (T_base_flange + T_object_camera or T_camera_target) or CSV");
  args->detection.Add(cmd, false);
  cmd->add_option("--camera", args->camera, "with --images: OpenCV YAML intrinsics");
  cmd->add_option("--robot-poses", args->robot_poses, "with --images: JSON of T_base_flange, one per image (sorted)");
  cmd->add_option("--method", args->method, "refined | park | tsai | horaud | andreff | daniilidis | shah | li")
      ->check(CLI::IsMember({"refined", "park", "tsai", "horaud", "andreff", "daniilidis", "shah", "li"}))
      ->capture_default_str();
  cmd->add_option("--pairs", args->pairs, "movement pairs: all | consecutive")
      ->check(CLI::IsMember({"all", "consecutive"}))->capture_default_str();
  cmd->add_option("--setup", args->setup, "eye-in-hand (X = T_flange_camera) | eye-to-hand (X = T_base_camera)")
      ->check(CLI::IsMember({"eye-in-hand", "eye-to-hand"}))->capture_default_str();
  cmd->add_option("-o,--output", args->output, "YAML file to write")->required();
  cmd->add_flag("--json", args->json, "print the result as one JSON object on stdout");
  cmd->add_option("--report", args->report, "also write an HTML report (one self-contained file)");
  cmd->add_option("--outliers", args->outliers, "none | precision (outlier elimination by precision assessment)")
      ->check(CLI::IsMember({"none", "precision"}))->capture_default_str();
  cmd->add_option("--bootstrap", args->bootstrap, "resamples of the poses for std_dev (0: none)")
      ->check(CLI::Range(0, 100000))->capture_default_str();
  cmd->add_option("--seed", args->seed, "seed of the bootstrap's resampling")->capture_default_str();
  cmd->add_flag("--allow-degenerate", args->allow_degenerate, "solve degenerate motions anyway (the warning stays in the output)");
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
