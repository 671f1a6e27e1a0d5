#include "flexvi/handeye/pose_set.h"

#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"

namespace flexvi {

namespace {

using nlohmann::json;

Rigid3 TransformFromJson(const json& j, const std::string& where) {
  if (j.is_array()) {
    Require(j.size() == 4, where + ": a pose matrix must be 4x4 (row-major)");
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r) {
      Require(j[r].is_array() && j[r].size() == 4, where + ": a pose matrix must be 4x4 (row-major)");
      for (int c = 0; c < 4; ++c) {
        Require(j[r][c].is_number(), where + ": a matrix entry is not a number (NaN?)");
        m(r, c) = j[r][c].get<double>();
      }
    }
    try {
      return Rigid3::FromMatrix(m);
    } catch (const Error& e) {
      throw Error(where + ": " + e.what());
    }
  }
  Require(j.is_object() && j.contains("translation"),
          where + ": expected a 4x4 matrix or {translation, quaternion_xyzw|quaternion_wxyz}");
  Eigen::Vector3d t;
  for (int i = 0; i < 3; ++i) t[i] = j.at("translation").at(i).get<double>();
  Eigen::Vector4d q;
  const bool xyzw = j.contains("quaternion_xyzw");
  Require(xyzw || j.contains("quaternion_wxyz"),
          where + ": give the quaternion as quaternion_xyzw or quaternion_wxyz (the order must be stated)");
  const json& jq = xyzw ? j.at("quaternion_xyzw") : j.at("quaternion_wxyz");
  for (int i = 0; i < 4; ++i) q[i] = jq.at(i).get<double>();
  Require(q.allFinite() && t.allFinite(), where + ": NaN in a pose");
  Require(std::abs(q.norm() - 1) < 1e-3, where + ": the quaternion is not unit (norm " +
                                             std::to_string(q.norm()) + ")");
  return xyzw ? Rigid3::FromQuaternionXyzw(q, t) : Rigid3::FromQuaternionWxyz(q, t);
}

void CheckSet(const PoseSet& p) {
  Require(p.T_base_flange.size() == p.T_camera_target.size(),
          "'" + p.source + "' has " + std::to_string(p.T_base_flange.size()) + " robot poses but " +
              std::to_string(p.T_camera_target.size()) + " camera poses: they must match one to one");
  Require(p.T_base_flange.size() >= 3, "'" + p.source + "' has " +
                                           std::to_string(p.T_base_flange.size()) +
                                           " poses; hand-eye calibration needs at least 3");
}

}  // namespace

PoseSet ParsePoseSetJson(const std::string& text, const std::string& source) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::exception& e) {
    throw Error("'" + source + "' is not valid JSON (" + std::string(e.what()) + ")");
  }
  PoseSet out;
  out.source = source;
  out.unit = doc.value("units", doc.value("unit", std::string("mm")));
  Require(doc.contains("poses") && doc["poses"].is_array(), "'" + source + "' has no \"poses\" array");
  int index = 0;
  for (const auto& p : doc["poses"]) {
    const std::string where = "'" + source + "' pose " + std::to_string(index++);
    if (p.contains("T_base_flange")) {
      out.T_base_flange.push_back(TransformFromJson(p["T_base_flange"], where + " T_base_flange"));
    } else if (p.contains("T_flange_base")) {
      out.T_base_flange.push_back(TransformFromJson(p["T_flange_base"], where + " T_flange_base").Inverse());
    }
    bool camera = false;
    for (const char* key : {"T_camera_target", "T_camera_object"})
      if (p.contains(key)) {
        out.T_camera_target.push_back(TransformFromJson(p[key], where + " " + key));
        camera = true;
      }
    for (const char* key : {"T_object_camera", "T_target_camera"})
      if (!camera && p.contains(key)) {
        out.T_camera_target.push_back(TransformFromJson(p[key], where + " " + key).Inverse());
        camera = true;
      }
  }
  CheckSet(out);
  return out;
}

PoseSet ParsePoseSetCsv(const std::string& text, const std::string& source) {
  std::istringstream in(text);
  std::string line;
  Require(static_cast<bool>(std::getline(in, line)), "'" + source + "' is empty");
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
  for (size_t i = 0; i < header.size(); ++i) col[header[i]] = static_cast<int>(i);
  auto has = [&](const std::string& name) {
    for (const char* k : {".tx", ".ty", ".tz", ".qx", ".qy", ".qz", ".qw"})
      if (!col.count(name + k)) return false;
    return true;
  };
  const char* robot_names[] = {"T_base_flange", "T_flange_base"};
  const char* camera_names[] = {"T_camera_target", "T_camera_object", "T_object_camera", "T_target_camera"};
  std::string robot, camera;
  for (const char* n : robot_names) if (robot.empty() && has(n)) robot = n;
  for (const char* n : camera_names) if (camera.empty() && has(n)) camera = n;
  Require(!robot.empty() && !camera.empty(),
          "'" + source + "' needs header columns <T>.tx,.ty,.tz,.qx,.qy,.qz,.qw for T_base_flange "
          "(or T_flange_base) and T_camera_target (or T_object_camera)");
  PoseSet out;
  out.source = source;
  int row = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) {
      try {
        v.push_back(std::stod(cell));
      } catch (const std::exception&) {
        throw Error("'" + source + "' row " + std::to_string(row + 1) + ": '" + cell + "' is not a number");
      }
    }
    Require(v.size() >= header.size(), "'" + source + "' row " + std::to_string(row + 1) + " has too few columns");
    auto read = [&](const std::string& n) {
      json j = {{"translation", {v[col[n + ".tx"]], v[col[n + ".ty"]], v[col[n + ".tz"]]}},
                {"quaternion_xyzw", {v[col[n + ".qx"]], v[col[n + ".qy"]], v[col[n + ".qz"]], v[col[n + ".qw"]]}}};
      return TransformFromJson(j, "'" + source + "' row " + std::to_string(row + 1) + " " + n);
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

std::vector<Rigid3> LoadRobotPoses(const std::string& path, std::string* unit) {
  json doc;
  try {
    doc = json::parse(ReadFile(path));
  } catch (const json::exception& e) {
    throw Error("'" + path + "' is not valid JSON (" + std::string(e.what()) + ")");
  }
  Require(doc.contains("poses") && doc["poses"].is_array(), "'" + path + "' has no \"poses\" array");
  if (unit) *unit = doc.value("units", doc.value("unit", std::string("mm")));
  std::vector<Rigid3> out;
  int index = 0;
  for (const auto& p : doc["poses"]) {
    const std::string where = "'" + path + "' pose " + std::to_string(index++);
    if (p.contains("T_base_flange")) {
      out.push_back(TransformFromJson(p["T_base_flange"], where + " T_base_flange"));
    } else {
      Require(p.contains("T_flange_base"), where + " has no T_base_flange (or T_flange_base)");
      out.push_back(TransformFromJson(p["T_flange_base"], where + " T_flange_base").Inverse());
    }
  }
  return out;
}

PoseSet LoadPoseSet(const std::string& path) {
  const std::string text = ReadFile(path);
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
  return json({{"units", poses.unit},
               {"convention", "T_base_flange: flange pose in the base frame; T_object_camera: camera "
                              "pose in the object frame (inverse of T_camera_object)"},
               {"poses", list}})
      .dump(1);
}

}  // namespace flexvi
