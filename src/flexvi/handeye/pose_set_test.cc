// Pose files against hostile input: every problem is a flexvi::Error naming the pose.
#include "flexvi/handeye/pose_set.h"

#include <gtest/gtest.h>

#include <functional>

#include <nlohmann/json.hpp>

#include "flexvi/core/error.h"

namespace flexvi {
namespace {

using nlohmann::json;

json Identity(double tx = 0) { return {{1, 0, 0, tx}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}; }

json Entry(double tx) { return {{"T_base_flange", Identity(tx)}, {"T_object_camera", Identity(2 * tx)}}; }

json Doc() { return {{"units", "mm"}, {"poses", {Entry(1), Entry(2), Entry(3), Entry(4)}}}; }

std::string ErrorOf(const json& doc) {
  try {
    ParsePoseSetJson(doc.dump(), "p.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(PoseSetParseTest, AGoodFileIsRead) {
  const PoseSet p = ParsePoseSetJson(Doc().dump(), "p.json");
  ASSERT_EQ(p.T_base_flange.size(), 4u);
  EXPECT_DOUBLE_EQ(p.T_base_flange[2].translation().x(), 3);
  EXPECT_DOUBLE_EQ(p.T_camera_target[2].translation().x(), -6);  // T_object_camera inverted
  json q = Doc();
  q["poses"][1]["T_base_flange"] = {{"translation", {1, 2, 3}}, {"quaternion_wxyz", {1, 0, 0, 0}}};
  EXPECT_DOUBLE_EQ(ParsePoseSetJson(q.dump(), "p.json").T_base_flange[1].translation().z(), 3);
}

TEST(PoseSetParseTest, WrongTypesAndShapesAreErrors) {
  std::vector<std::pair<std::string, json>> cases;
  auto add = [&](const std::string& name, const std::function<void(json&)>& change) {
    json d = Doc();
    change(d);
    cases.emplace_back(name, d);
  };
  cases.emplace_back("top level not an object", json::array({1, 2}));
  add("units not a string", [](json& d) { d["units"] = 5; });
  add("units with a newline", [](json& d) { d["units"] = "mm\nsystem('touch x')"; });
  add("poses not an array", [](json& d) { d["poses"] = "x"; });
  add("entry not an object", [](json& d) { d["poses"][1] = 7; });
  add("missing robot pose", [](json& d) { d["poses"][1].erase("T_base_flange"); });
  add("missing camera pose", [](json& d) { d["poses"][2].erase("T_object_camera"); });
  add("both robot keys", [](json& d) { d["poses"][0]["T_flange_base"] = Identity(); });
  add("two camera keys", [](json& d) { d["poses"][0]["T_camera_target"] = Identity(); });
  add("extra row element", [](json& d) { d["poses"][0]["T_base_flange"][0].push_back(0); });
  add("extra row", [](json& d) { d["poses"][0]["T_base_flange"].push_back({0, 0, 0, 1}); });
  add("translation of 1e200", [](json& d) { d["poses"][0]["T_base_flange"][0][3] = 1e200; });
  add("matrix entry a string", [](json& d) { d["poses"][0]["T_base_flange"][1][1] = "1"; });
  add("translation too long", [](json& d) {
    d["poses"][0]["T_base_flange"] = {{"translation", {1, 2, 3, 4}}, {"quaternion_xyzw", {0, 0, 0, 1}}};
  });
  add("translation not numbers", [](json& d) {
    d["poses"][0]["T_base_flange"] = {{"translation", {"1", 2, 3}}, {"quaternion_xyzw", {0, 0, 0, 1}}};
  });
  add("quaternion too short", [](json& d) {
    d["poses"][0]["T_base_flange"] = {{"translation", {1, 2, 3}}, {"quaternion_xyzw", {0, 0, 1}}};
  });
  add("translation an object", [](json& d) {
    d["poses"][0]["T_base_flange"] = {{"translation", {{"x", 1}}}, {"quaternion_xyzw", {0, 0, 0, 1}}};
  });
  add("both quaternion keys", [](json& d) {
    d["poses"][0]["T_base_flange"] = {
        {"translation", {1, 2, 3}}, {"quaternion_xyzw", {0, 0, 0, 1}}, {"quaternion_wxyz", {1, 0, 0, 0}}};
  });
  add("quaternion translation of 1e200", [](json& d) {
    d["poses"][0]["T_base_flange"] = {{"translation", {1e200, 2, 3}}, {"quaternion_xyzw", {0, 0, 0, 1}}};
  });
  for (const auto& [name, doc] : cases) {
    const std::string e = ErrorOf(doc);
    EXPECT_FALSE(e.empty()) << name;
    EXPECT_EQ(e.find("json.exception"), std::string::npos) << name << ": " << e;
  }
  // The entry is named, and a missing pose is never skipped (that realigned all later poses).
  EXPECT_NE(ErrorOf(cases[5].second).find("pose 1"), std::string::npos) << ErrorOf(cases[5].second);
  EXPECT_NE(ErrorOf(cases[6].second).find("pose 2"), std::string::npos) << ErrorOf(cases[6].second);
  EXPECT_NE(ErrorOf(cases[6].second).find("no camera pose"), std::string::npos);
}

TEST(PoseSetParseTest, RobotPosesAreCheckedAlike) {
  json d = Doc();
  std::string unit;
  EXPECT_EQ(ParseRobotPoses(d.dump(), "r.json", &unit).size(), 4u);
  d["poses"][3] = "x";
  EXPECT_THROW(ParseRobotPoses(d.dump(), "r.json", &unit), Error);
  EXPECT_THROW(ParseRobotPoses("[]", "r.json", &unit), Error);
  EXPECT_THROW(ParseRobotPoses(R"({"units": 3, "poses": []})", "r.json", &unit), Error);
}

TEST(PoseSetParseTest, JsonErrorsAreShortAndPlain) {
  const std::string junk = "{\"poses\": [" + std::string(130000, 'x');
  try {
    ParsePoseSetJson(junk, "p.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_LT(std::string(e.what()).size(), 300u);
    EXPECT_EQ(std::string(e.what()).find("json.exception"), std::string::npos) << e.what();
  }
}

TEST(PoseSetParseTest, CsvCellsAreWholeNumbers) {
  const std::string header =
      "T_base_flange.tx,T_base_flange.ty,T_base_flange.tz,T_base_flange.qx,T_base_flange.qy,T_base_flange.qz,"
      "T_base_flange.qw,T_camera_target.tx,T_camera_target.ty,T_camera_target.tz,T_camera_target.qx,"
      "T_camera_target.qy,T_camera_target.qz,T_camera_target.qw\n";
  const std::string row = "1,2,3,0,0,0,1,4,5,6,0,0,0,1\n";
  EXPECT_EQ(ParsePoseSetCsv(header + row + row + row, "p.csv").T_base_flange.size(), 3u);
  for (const std::string& bad : std::vector<std::string>{"1abc,2,3,0,0,0,1,4,5,6,0,0,0,1\n", "1,2,3,0,0,0,1,4,5,6,0,0,0,1,9\n",
                                 "1,2,3,0,0,0,1,4,5,6,0,0,0,nan\n", "1,2,3,0,0,0,1,4,5,6,0,0,0,\n",
                                 "1e200,2,3,0,0,0,1,4,5,6,0,0,0,1\n"})
    EXPECT_THROW(ParsePoseSetCsv(header + row + bad + row, "p.csv"), Error) << bad;
  // Two robot poses in one header.
  EXPECT_THROW(ParsePoseSetCsv("T_flange_base.tx,T_flange_base.ty,T_flange_base.tz,T_flange_base.qx,"
                               "T_flange_base.qy,T_flange_base.qz,T_flange_base.qw," + header + row,
                               "p.csv"),
               Error);
}

}  // namespace
}  // namespace flexvi
