// Hand-eye YAML: what the writer writes the reader reads, and the reader refuses files
// without a rigid X.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "flexvi/core/error.h"
#include "flexvi/io/handeye_yaml.h"
#include "flexvi/synth/handeye_poses.h"

namespace flexvi {
namespace {

HandEyeCalibration Solved(HandEyeSetup setup) {
  SynthHandEyeOptions so;
  so.num_poses = 10;
  HandEyeCalibrationOptions o;
  o.handeye.setup = setup;
  o.handeye.bootstrap_samples = 20;
  o.handeye.method = HandEyeMethod::kParkMartin;
  o.handeye.check_other_setup = false;
  return RunHandEyeCalibration(MakeSyntheticHandEye(so).poses, o);
}

TEST(HandEyeYamlTest, ReaderReadsWhatTheWriterWrote) {
  for (const auto setup : {HandEyeSetup::kEyeInHand, HandEyeSetup::kEyeToHand}) {
    const HandEyeCalibration c = Solved(setup);
    const HandEyeFile f = ParseHandEyeYaml(HandEyeToYaml(c), "h.yaml");
    EXPECT_TRUE(f.X.Matrix().isApprox(c.result.X.Matrix(), 1e-12));
    EXPECT_EQ(f.x_name, setup == HandEyeSetup::kEyeInHand ? "T_flange_camera" : "T_base_camera");
    EXPECT_EQ(f.setup, setup == HandEyeSetup::kEyeInHand ? "eye-in-hand" : "eye-to-hand");
    EXPECT_EQ(f.unit, "mm");
    EXPECT_EQ(f.method, "park");
    // The JSON holds the same X, row-major.
    const auto j = nlohmann::json::parse(HandEyeToJson(c));
    EXPECT_DOUBLE_EQ(j[f.x_name][0][3].get<double>(), c.result.X.translation().x());
    EXPECT_DOUBLE_EQ(j["translation_variance_sum"].get<double>(), c.result.translation_variance_sum);
  }
}

TEST(HandEyeYamlTest, FilesWithoutARigidXAreRefused) {
  EXPECT_THROW(ParseHandEyeYaml("%YAML:1.0\n---\nunit: mm\n", "a.yaml"), Error);
  const std::string not_rigid =
      "%YAML:1.0\n---\nT_flange_camera: !!opencv-matrix\n   rows: 4\n   cols: 4\n   dt: d\n"
      "   data: [ 2., 0., 0., 1., 0., 1., 0., 2., 0., 0., 1., 3., 0., 0., 0., 1. ]\n";
  try {
    ParseHandEyeYaml(not_rigid, "b.yaml");
    FAIL() << "a scaled rotation was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not a rigid transform"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ParseHandEyeYaml("[1, 2]", "c.yaml"), Error);
}

}  // namespace
}  // namespace flexvi
