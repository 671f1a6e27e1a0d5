#include "flexvi/io/handeye_yaml.h"

#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/finite_check.h"
#include "flexvi/core/text.h"
#include "flexvi/io/experiment_json.h"
#include "flexvi/io/json_values.h"
#include "flexvi/io/opencv_storage.h"

namespace flexvi {

namespace {

std::string SetupName(HandEyeSetup s) { return s == HandEyeSetup::kEyeInHand ? "eye-in-hand" : "eye-to-hand"; }

std::string StdDevFrame(const HandEyeResult& r) {
  return "rotation: X = Exp(d) X_hat, d about the " + r.x_parent + " frame's axes, degrees; translation along the " +
         r.x_parent + " frame's axes, " + r.unit;
}

nlohmann::json StdDevJson(const HandEyeStdDev& s) {
  if (!s.available) return nullptr;
  return {{"translation", {s.translation.x(), s.translation.y(), s.translation.z()}},
          {"rotation_deg", {s.rotation_deg.x(), s.rotation_deg.y(), s.rotation_deg.z()}}};
}

cv::Mat Column(const std::vector<double>& v) { return cv::Mat(v, true); }

void WriteStdDevYaml(cv::FileStorage& fs, const std::string& key, const HandEyeStdDev& s) {
  if (!s.available) {
    fs << key + "_reason" << s.reason;
    return;
  }
  fs << key << "{";
  fs << "translation" << Column({s.translation.x(), s.translation.y(), s.translation.z()});
  fs << "rotation_deg" << Column({s.rotation_deg.x(), s.rotation_deg.y(), s.rotation_deg.z()});
  fs << "}";
  fs << key + "_method" << s.method;
}

}  // namespace

std::string HandEyeToYaml(const HandEyeCalibration& c) {
  const HandEyeResult& r = c.result;
  const HandEyeOutlierSelection& e = c.elimination;
  cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  cv::Mat m;
  cv::eigen2cv(Eigen::Matrix4d(r.X.Matrix()), m);
  fs << r.x_name << m;
  const Eigen::Vector4d q = r.X.QuaternionXyzw();
  const Eigen::Vector3d rpy = r.X.RollPitchYaw() * (180.0 / M_PI);
  fs << "translation" << Column({r.X.translation().x(), r.X.translation().y(), r.X.translation().z()});
  fs << "quaternion_xyzw" << Column({q[0], q[1], q[2], q[3]});
  fs << "roll_pitch_yaw_deg" << Column({rpy[0], rpy[1], rpy[2]});
  fs << "unit" << r.unit;
  fs << "method" << c.MethodName();
  fs << "setup" << SetupName(c.options.setup);
  WriteStdDevYaml(fs, "std_dev", r.std_dev);
  WriteStdDevYaml(fs, "std_dev_covariance", r.std_dev_covariance);
  fs << "std_dev_frame" << StdDevFrame(r);
  if (r.has_solver) fs << "solver_converged" << static_cast<int>(r.converged);
  fs << "translation_variance"
     << Column({r.translation_variance.x(), r.translation_variance.y(), r.translation_variance.z()});
  fs << "translation_variance_sum" << r.translation_variance_sum;
  fs << "rotation_spread_deg" << r.rotation_spread_deg;
  if (e.done) {
    fs << "outlier_elimination_threshold" << e.threshold;
    fs << "outlier_elimination_poses_kept" << cv::Mat(e.poses, true);
    fs << "outlier_elimination_movements_kept" << static_cast<int>(e.movements.size());
    fs << "outlier_elimination_var_sum_before" << e.var_sum_before;
  }
  fs << "warnings" << "[";
  for (const auto& w : HandEyeWarnings(c)) fs << w;
  fs << "]";
  return fs.releaseAndGetString();
}

std::vector<std::string> HandEyeWarnings(const HandEyeCalibration& c) {
  std::vector<std::string> w = c.result.warnings;
  const HandEyeOutlierSelection& e = c.elimination;
  if (e.done && !e.poses_without_movements.empty())
    w.push_back(PosesWithoutMovementsText(e.poses_without_movements) +
                " by the outlier elimination: X does not rest on them, yet they count in Var_sum");
  return w;
}

nlohmann::json HandEyeJson(const HandEyeCalibration& c) {
  using nlohmann::json;
  const HandEyeResult& r = c.result;
  const HandEyeOptions& o = c.options;
  const HandEyeOutlierSelection& e = c.elimination;
  const double deg = 180.0 / M_PI;
  json movements = json::array();
  for (const auto& m : r.movements)
    movements.push_back({{"i", m.i}, {"j", m.j}, {"translation", m.translation}, {"rotation_deg", m.rotation_deg}});
  json per_pose = json::array();
  for (const auto& p : r.fixed_per_pose)
    per_pose.push_back({{"translation", {p.translation().x(), p.translation().y(), p.translation().z()}}});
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
            {"method", c.MethodName()},
            {"pairs", o.pairs == PairMode::kAll ? "all" : "consecutive"},
            {"setup", SetupName(o.setup)},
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
            {"warnings", HandEyeWarnings(c)},
            {"notes", r.notes}};
  if (!r.std_dev.available) j["std_dev_reason"] = r.std_dev.reason;
  if (!r.std_dev_covariance.available) j["std_dev_covariance_reason"] = r.std_dev_covariance.reason;
  if (r.has_solver) {
    j["solver"] = {{"converged", r.converged}, {"iterations", r.solver_iterations}, {"termination", r.solver_termination}};
  } else {
    j["solver"] = nullptr;
    j["solver_reason"] = "closed form: no iterative solver";
  }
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
  if (c.reprojection_rms_px >= 0) j["reprojection_rms_px"] = c.reprojection_rms_px;
  return j;
}

std::string HandEyeToJson(const HandEyeCalibration& c) { return FiniteJsonText(HandEyeJson(c)); }

HandEyeFile ParseHandEyeYaml(const std::string& text, const std::string& source) {
  const cv::FileStorage fs = OpenStorage(text, source);
  HandEyeFile out;
  for (const char* name : {"T_flange_camera", "T_base_camera"})
    if (!fs[name].empty()) out.x_name = name;
  Require(!out.x_name.empty(), Quote(source) + " is not a hand-eye file: it has neither T_flange_camera nor T_base_camera");
  const Eigen::Matrix4d m = ReadStorageMatrix(fs, out.x_name, 4, 4, source);
  try {
    out.X = Rigid3::FromMatrix(m);
  } catch (const Error& e) {
    throw Error(Quote(source) + ": " + out.x_name + " is not a rigid transform (" + e.what() + ")");
  }
  out.unit = ReadStorageWord(fs, "unit", source);
  const cv::FileNode method = fs["method"], setup = fs["setup"];
  if (method.isString()) out.method = ShortReason(method.string(), 200);
  if (setup.isString()) out.setup = setup.string();
  if (out.setup.empty()) out.setup = out.x_name == "T_flange_camera" ? "eye-in-hand" : "eye-to-hand";
  Require(out.setup == "eye-in-hand" || out.setup == "eye-to-hand",
          Quote(source) + ": setup " + Quote(out.setup) + " is neither eye-in-hand nor eye-to-hand");
  return out;
}

HandEyeFile ReadHandEyeYaml(const std::string& path) { return ParseHandEyeYaml(ReadFile(path, kCalibrationFile), path); }

}  // namespace flexvi
