#include "flexvi/handeye/pose_set.h"

#include <cctype>
#include <cmath>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "flexvi/core/error.h"
#include "flexvi/core/finite_check.h"
#include "flexvi/core/files.h"
#include "flexvi/core/text.h"

namespace flexvi {

namespace {

using nlohmann::json;

// Largest translation a pose file may hold (in its unit): squares and sums of such
// values stay far from overflow in the solvers' variances.
constexpr double kMaxTranslation = 1e9;

Rigid3 TransformFromJson(const json& j, const std::string& where) {
  const std::string layout = ": expected a 4x4 matrix (row-major) or {\"translation\": [x, y, z], "
                             "\"quaternion_xyzw\" or \"quaternion_wxyz\": [4 numbers]}";
  Rigid3 out;
  if (j.is_array()) {
    Require(j.size() == 4, where + ": a pose matrix must be 4x4 (row-major), this one has " +
                               std::to_string(j.size()) + " rows");
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r) {
      Require(j[r].is_array() && j[r].size() == 4,
              where + ": row " + std::to_string(r) + " of a pose matrix must hold 4 numbers");
      for (int c = 0; c < 4; ++c) {
        Require(j[r][c].is_number(), where + ": a matrix entry is not a number (NaN?)");
        m(r, c) = j[r][c].get<double>();
      }
    }
    try {
      out = Rigid3::FromMatrix(m);
    } catch (const Error& e) {
      throw Error(where + ": " + e.what());
    }
  } else {
    Require(j.is_object() && j.contains("translation"), where + layout);
    const bool xyzw = j.contains("quaternion_xyzw"), wxyz = j.contains("quaternion_wxyz");
    Require(xyzw || wxyz,
            where + ": give the quaternion as quaternion_xyzw or quaternion_wxyz (the order must be stated)");
    Require(!(xyzw && wxyz), where + ": both quaternion_xyzw and quaternion_wxyz are given; keep one");
    for (const auto& item : j.items())
      Require(item.key() == "translation" || item.key() == "quaternion_xyzw" || item.key() == "quaternion_wxyz",
              where + ": unknown key " + Quote(item.key()) + layout);
    auto numbers = [&](const json& a, size_t n, const char* name) {
      Require(a.is_array() && a.size() == n, where + ": " + name + " must be an array of " + std::to_string(n) +
                                                 " numbers");
      Eigen::VectorXd v(n);
      for (size_t i = 0; i < n; ++i) {
        Require(a[i].is_number(), where + ": " + name + " holds something that is not a number");
        v[i] = a[i].get<double>();
      }
      return v;
    };
    const Eigen::Vector3d t = numbers(j.at("translation"), 3, "translation");
    const Eigen::Vector4d q = numbers(xyzw ? j.at("quaternion_xyzw") : j.at("quaternion_wxyz"), 4,
                                      xyzw ? "quaternion_xyzw" : "quaternion_wxyz");
    Require(q.allFinite() && t.allFinite(), where + ": NaN in a pose");
    Require(std::abs(q.norm() - 1) < 1e-3, where + ": the quaternion is not unit (norm " +
                                               std::to_string(q.norm()) + ")");
    out = xyzw ? Rigid3::FromQuaternionXyzw(q, t) : Rigid3::FromQuaternionWxyz(q, t);
  }
  Require(out.translation().cwiseAbs().maxCoeff() <= kMaxTranslation,
          where + ": a translation over 1e9 (in the file's unit): check the units and the layout");
  return out;
}

// The one robot pose (T_base_flange) of a pose file's entry; false when the entry has
// none and !required.
bool RobotPoseOfEntry(const json& p, const std::string& where, Rigid3* out) {
  const bool forward = p.contains("T_base_flange"), inverse = p.contains("T_flange_base");
  Require(!(forward && inverse), where + " has both T_base_flange and T_flange_base: keep one");
  if (forward) *out = TransformFromJson(p["T_base_flange"], where + " T_base_flange");
  if (inverse) *out = TransformFromJson(p["T_flange_base"], where + " T_flange_base").Inverse();
  return forward || inverse;
}

bool CameraPoseOfEntry(const json& p, const std::string& where, Rigid3* out) {
  int found = 0;
  for (const char* key : {"T_camera_target", "T_camera_object"})
    if (p.contains(key)) {
      *out = TransformFromJson(p[key], where + " " + key);
      ++found;
    }
  for (const char* key : {"T_object_camera", "T_target_camera"})
    if (p.contains(key)) {
      *out = TransformFromJson(p[key], where + " " + key).Inverse();
      ++found;
    }
  Require(found <= 1, where + " gives the camera pose twice (T_camera_target, T_camera_object, "
                              "T_object_camera, T_target_camera): keep one");
  return found == 1;
}

// The document's "units" (default mm) and its "poses" array, with their types checked.
const json& PosesOfDocument(const json& doc, const std::string& source, std::string* unit) {
  Require(doc.is_object(), Quote(source) + " is not a JSON object {\"units\": ..., \"poses\": [...]}");
  std::string u = "mm";
  for (const char* key : {"units", "unit"})
    if (doc.contains(key)) {
      Require(doc[key].is_string(), Quote(source) + ": \"" + key + "\" is not a string (e.g. \"mm\")");
      u = doc[key].get<std::string>();
      bool word = !u.empty() && u.size() <= 16;
      for (char c : u) word = word && std::isalpha(static_cast<unsigned char>(c));
      Require(word, Quote(source) + ": \"" + key + "\" " + Quote(u) + " is not a unit name (letters, e.g. mm)");
      break;
    }
  if (unit) *unit = u;
  Require(doc.contains("poses") && doc["poses"].is_array(), Quote(source) + " has no \"poses\" array");
  const json& poses = doc["poses"];
  for (size_t i = 0; i < poses.size(); ++i)
    Require(poses[i].is_object(), Quote(source) + " pose " + std::to_string(i) +
                                      " is not an object {\"T_base_flange\": ..., ...}");
  return poses;
}

json ParseJsonDocument(const std::string& text, const std::string& source) {
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    // Where, not nlohmann's wording ("last read: ...").
    throw Error(Quote(source) + " is not valid JSON (a syntax error at byte " + std::to_string(e.byte) +
                "): check the file");
  } catch (const json::exception& e) {
    throw Error(Quote(source) + " is not valid JSON (" + ShortReason(e.what()) + ")");
  }
}

void CheckSet(const PoseSet& p) {
  Require(p.T_base_flange.size() == p.T_camera_target.size(),
          Quote(p.source) + " has " + std::to_string(p.T_base_flange.size()) + " robot poses but " +
              std::to_string(p.T_camera_target.size()) + " camera poses: they must match one to one");
  Require(p.T_base_flange.size() >= 3, Quote(p.source) + " has " +
                                           std::to_string(p.T_base_flange.size()) +
                                           " poses; hand-eye calibration needs at least 3");
}

}  // namespace

PoseSet ParsePoseSetJson(const std::string& text, const std::string& source) {
  const json doc = ParseJsonDocument(text, source);
  PoseSet out;
  out.source = source;
  const json& poses = PosesOfDocument(doc, source, &out.unit);
  for (size_t i = 0; i < poses.size(); ++i) {
    const std::string where = Quote(source) + " pose " + std::to_string(i);
    Rigid3 robot, camera;
    // An entry missing either pose is refused: skipping it would pair every later robot
    // pose with the wrong camera pose.
    Require(RobotPoseOfEntry(poses[i], where, &robot), where + " has no robot pose (T_base_flange or T_flange_base)");
    Require(CameraPoseOfEntry(poses[i], where, &camera),
            where + " has no camera pose (T_camera_target, T_camera_object, T_object_camera or T_target_camera)");
    out.T_base_flange.push_back(robot);
    out.T_camera_target.push_back(camera);
  }
  CheckSet(out);
  return out;
}

PoseSet ParsePoseSetCsv(const std::string& text, const std::string& source) {
  std::istringstream in(text);
  std::string line;
  Require(static_cast<bool>(std::getline(in, line)), Quote(source) + " is empty");
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) {
      while (!cell.empty() && (cell.back() == '\r' || cell.back() == ' ')) cell.pop_back();
      while (!cell.empty() && cell.front() == ' ') cell.erase(cell.begin());
      header.push_back(cell);
    }
  }
  std::map<std::string, int> col;
  for (size_t i = 0; i < header.size(); ++i)
    Require(col.emplace(header[i], static_cast<int>(i)).second,
            Quote(source) + ": header column " + Quote(header[i]) + " appears twice");
  auto has = [&](const std::string& name) {
    for (const char* k : {".tx", ".ty", ".tz", ".qx", ".qy", ".qz", ".qw"})
      if (!col.count(name + k)) return false;
    return true;
  };
  const char* robot_names[] = {"T_base_flange", "T_flange_base"};
  const char* camera_names[] = {"T_camera_target", "T_camera_object", "T_object_camera", "T_target_camera"};
  std::string robot, camera;
  for (const char* n : robot_names)
    if (has(n)) {
      Require(robot.empty(), Quote(source) + " has columns for both T_base_flange and T_flange_base: keep one");
      robot = n;
    }
  for (const char* n : camera_names)
    if (has(n)) {
      Require(camera.empty(), Quote(source) + " has columns for two camera poses (" + camera + ", " + n +
                                  "): keep one");
      camera = n;
    }
  Require(!robot.empty() && !camera.empty(),
          Quote(source) + " needs header columns <T>.tx,.ty,.tz,.qx,.qy,.qz,.qw for T_base_flange "
          "(or T_flange_base) and T_camera_target (or T_object_camera)");
  PoseSet out;
  out.source = source;
  int row = 0;
  while (std::getline(in, line)) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) {
      double x = 0;
      Require(ParseFiniteDouble(cell, &x),
              Quote(source) + " row " + std::to_string(row + 1) + ": " + Quote(cell) + " is not a finite number");
      v.push_back(x);
    }
    Require(line.back() != ',', Quote(source) + " row " + std::to_string(row + 1) + " ends with an empty cell");
    Require(v.size() == header.size(), Quote(source) + " row " + std::to_string(row + 1) + " has " +
                                           std::to_string(v.size()) + " columns, the header " +
                                           std::to_string(header.size()));
    auto read = [&](const std::string& n) {
      json j = {{"translation", {v[col[n + ".tx"]], v[col[n + ".ty"]], v[col[n + ".tz"]]}},
                {"quaternion_xyzw", {v[col[n + ".qx"]], v[col[n + ".qy"]], v[col[n + ".qz"]], v[col[n + ".qw"]]}}};
      return TransformFromJson(j, Quote(source) + " row " + std::to_string(row + 1) + " " + n);
    };
    const Rigid3 r = read(robot), c = read(camera);
    out.T_base_flange.push_back(robot == "T_base_flange" ? r : r.Inverse());
    const bool camera_forward = camera == "T_camera_target" || camera == "T_camera_object";
    out.T_camera_target.push_back(camera_forward ? c : c.Inverse());
    ++row;
  }
  CheckSet(out);
  return out;
}

std::vector<Rigid3> ParseRobotPoses(const std::string& text, const std::string& source, std::string* unit) {
  const json doc = ParseJsonDocument(text, source);
  const json& poses = PosesOfDocument(doc, source, unit);
  std::vector<Rigid3> out;
  for (size_t i = 0; i < poses.size(); ++i) {
    const std::string where = Quote(source) + " pose " + std::to_string(i);
    Rigid3 robot;
    Require(RobotPoseOfEntry(poses[i], where, &robot), where + " has no T_base_flange (or T_flange_base)");
    out.push_back(robot);
  }
  return out;
}

std::vector<Rigid3> LoadRobotPoses(const std::string& path, std::string* unit) {
  return ParseRobotPoses(ReadFile(path, kPoseFile), path, unit);
}

PoseSet LoadPoseSet(const std::string& path) {
  const std::string text = ReadFile(path, kPoseFile);
  if (path.size() > 4 && path.substr(path.size() - 4) == ".csv") return ParsePoseSetCsv(text, path);
  return ParsePoseSetJson(text, path);
}

std::string PoseSetToJson(const PoseSet& poses) {
  auto matrix = [](const Rigid3& t) {
    const Eigen::Matrix4d m = t.Matrix();
    json rows = json::array();
    for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
    return rows;
  };
  json list = json::array();
  for (size_t i = 0; i < poses.T_base_flange.size(); ++i)
    list.push_back({{"T_base_flange", matrix(poses.T_base_flange[i])},
                    {"T_object_camera", matrix(poses.T_camera_target[i].Inverse())}});
  return FiniteJsonText(json({{"units", poses.unit},
               {"convention", "T_base_flange: flange pose in the base frame; T_object_camera: camera "
                              "pose in the object frame (inverse of T_camera_object)"},
               {"poses", list}}));
}

}  // namespace flexvi
