// Hand-eye input: matched robot and camera poses, read from the formats users have.
//
// Internally every set is held as G_i = T_base_flange (robot) and V_i = T_camera_target
// (the target's pose in the camera frame, as PnP gives it). Files state their direction
// in their key or column names, never guessed:
//  - JSON as the 2014 toolbox wrote it: {"units": "mm", "poses": [{"T_base_flange": 4x4,
//    "T_object_camera": 4x4}, ...]} (row-major; T_object_camera is inverted on reading);
//    "T_camera_target" / "T_camera_object" / "T_target_camera" / "T_flange_base" are
//    accepted as well, each read in its own direction.
//  - JSON with quaternions: each of those keys may instead hold {"translation": [x, y, z],
//    "quaternion_xyzw": [...]} or {"translation": ..., "quaternion_wxyz": [...]}.
//  - CSV with a header row whose names carry frame and order, e.g.
//    T_base_flange.tx,.ty,.tz,.qx,.qy,.qz,.qw,T_camera_target.tx,...: columns
//    <transform>.tx ty tz qx qy qz qw (any order of columns).
#pragma once

#include <string>
#include <vector>

#include "flexvi/geometry/rigid3.h"

namespace flexvi {

struct PoseSet {
  std::vector<Rigid3> T_base_flange;
  std::vector<Rigid3> T_camera_target;
  std::string unit = "mm";
  std::string source;  // file it came from
};

// Reads .json or .csv; throws flexvi::Error naming the pose and the problem (NaN,
// wrong types or lengths, an entry missing its robot or camera pose, a pose given twice,
// translations over 1e9, CSV cells that are not wholly a number,
// non-orthonormal rotation, last row not 0 0 0 1, mismatched counts, fewer than 3 poses).
PoseSet LoadPoseSet(const std::string& path);
PoseSet ParsePoseSetJson(const std::string& text, const std::string& source);
PoseSet ParsePoseSetCsv(const std::string& text, const std::string& source);
// Robot poses only ({"units": ..., "poses": [{"T_base_flange": ...}]}, or T_flange_base),
// for pairing with camera poses computed from images.
std::vector<Rigid3> LoadRobotPoses(const std::string& path, std::string* unit);
std::vector<Rigid3> ParseRobotPoses(const std::string& text, const std::string& source, std::string* unit);
std::vector<Rigid3> ParseRobotPoses(const std::string& text, const std::string& source, std::string* unit);

// Writes the 2014 JSON form (T_base_flange, T_object_camera).
std::string PoseSetToJson(const PoseSet& poses);

}  // namespace flexvi
