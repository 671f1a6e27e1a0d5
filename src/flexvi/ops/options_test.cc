// The option table's visitors: JSON in and out, unknown names, ranges, the Markdown page.
#include <gtest/gtest.h>

#include "flexvi/core/error.h"
#include "flexvi/ops/calibrate_camera.h"
#include "flexvi/ops/detection.h"
#include "flexvi/ops/options_json.h"

namespace flexvi::ops {
namespace {

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(OptionsTest, JsonSetsTheGivenOptionsAndLeavesTheRestAtTheirDefaults) {
  DetectionRequest r;
  OptionsFromJson(nlohmann::json{{"detector", "sector"}, {"min_corners", 12}}, &r);
  EXPECT_EQ(r.detector, "sector");
  EXPECT_EQ(r.min_corners, 12);
  EXPECT_FALSE(r.opencv_corners);
  const nlohmann::json out = OptionsToJson(r);
  EXPECT_EQ(out, (nlohmann::json{{"detector", "sector"}, {"opencv_corners", false}, {"min_corners", 12}}));
}

TEST(OptionsTest, UnknownNamesWrongTypesAndRangesAreOneLineNamingTheOption) {
  DetectionRequest r;
  const std::string unknown = ErrorOf([&] { OptionsFromJson(nlohmann::json{{"min_corner", 12}}, &r); });
  EXPECT_EQ(unknown, "unknown option 'min_corner': the options are detector, opencv_corners, min_corners");
  // The host's options are not a request's.
  EXPECT_NE(ErrorOf([&] { OptionsFromJson(nlohmann::json{{"cache", "/tmp"}}, &r); }), "");
  EXPECT_NE(ErrorOf([&] { OptionsFromJson(nlohmann::json{{"threads", 3}}, &r); }), "");
  EXPECT_EQ(ErrorOf([&] { OptionsFromJson(nlohmann::json{{"min_corners", 3}}, &r); }),
            "'min_corners' must be between 4 and 100000 (boards with ids (charuco, aprilgrid): an image or pair "
            "counts with at least this many corners)");
  EXPECT_EQ(ErrorOf([&] { OptionsFromJson(nlohmann::json{{"min_corners", 8.5}}, &r); }),
            "'min_corners' must be a whole number");
  EXPECT_EQ(ErrorOf([&] { OptionsFromJson(nlohmann::json{{"min_corners", 1e30}}, &r); }),
            "'min_corners' must be a whole number");
  EXPECT_EQ(ErrorOf([&] { OptionsFromJson(nlohmann::json{{"min_corners", 18446744073709551615ull}}, &r); }),
            "'min_corners' must be between 4 and 100000");
  EXPECT_EQ(ErrorOf([&] { OptionsFromJson(nlohmann::json{{"opencv_corners", 1}}, &r); }),
            "'opencv_corners' must be true or false");
  EXPECT_EQ(ErrorOf([&] { OptionsFromJson(nlohmann::json{{"detector", "fast"}}, &r); }),
            "'detector' must be one of classic, sector, not 'fast'");
  EXPECT_EQ(r.min_corners, 8) << "a refused request changed the options";
}

TEST(OptionsTest, OpenCvCornersMapsOntoEveryDetectorSettingOfOpenCvsSample) {
  DetectionRequest r;
  r.opencv_corners = true;
  r.no_cache = true;
  const DetectorOptions d = r.ToDetectorOptions();
  const DetectorOptions defaults;
  EXPECT_FALSE(d.symmetric_refinement);
  EXPECT_EQ(d.subpix_blur_sigma_px, 0);
  EXPECT_TRUE(d.search_full_resolution);
  EXPECT_EQ(d.cache_dir, "");
  EXPECT_EQ(d.min_corners, defaults.min_corners);
  EXPECT_EQ(d.subpix_half_window, defaults.subpix_half_window);
}

TEST(OptionsTest, TheMarkdownTableHasEveryOptionWithItsFlagDefaultAndRange) {
  const std::string md = OptionsMarkdown<DetectionRequest>();
  EXPECT_NE(md.find("| `min_corners` | `--min-corners` | 8 |  | between 4 and 100000 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| `detector` | `--detector` | `classic` |  | `classic`, `sector` |"), std::string::npos) << md;
  EXPECT_NE(md.find("(command line only)"), std::string::npos);
}

TEST(OptionsTest, TheCameraRequestMapsEveryOptionOntoTheSolverAsTheCommandLine) {
  CalibrateCameraRequest r;
  OptionsFromJson(nlohmann::json{{"fix_k3", true},
                                 {"rational", true},
                                 {"uncertainty_distance", {400, 900}},
                                 {"bootstrap_samples", 20},
                                 {"seed", 7},
                                 {"min_corners", 12},
                                 {"opencv_corners", true}},
                  &r);
  const MonoCalibrationOptions o = r.SolverOptions();
  EXPECT_TRUE(o.fix_k3);
  EXPECT_EQ(o.model, DistortionModel::kRational8);
  EXPECT_EQ(o.std_dev_options.bootstrap_samples, 20);
  EXPECT_EQ(o.std_dev_options.seed, 7u);
  EXPECT_EQ(r.MapOptions().distances, (std::vector<double>{400, 900}));
  EXPECT_TRUE(r.detection.ToDetectorOptions().search_full_resolution);
  EXPECT_EQ(r.detection.ToDetectorOptions().min_corners, 12);
  // The defaults are the solver's own.
  EXPECT_EQ(CalibrateCameraRequest().SolverOptions().outlier_sigmas, MonoCalibrationOptions().outlier_sigmas);
  EXPECT_EQ(ErrorOf([&] { OptionsFromJson(nlohmann::json{{"bootstrap_samples", 5}}, &r); }),
            "'bootstrap_samples' must be between 10 and 100000 (bootstrap resamples)");
  EXPECT_EQ(ErrorOf([&] { OptionsFromJson(nlohmann::json{{"std_dev_method", "jackknife"}}, &r); }),
            "'std_dev_method' must be one of bootstrap, covariance, not 'jackknife'");
  const std::string unknown = ErrorOf([&] { OptionsFromJson(nlohmann::json{{"fix_k4", true}}, &r); });
  EXPECT_EQ(unknown.rfind("unknown option 'fix_k4': the options are images, pattern, detector, ", 0), 0u) << unknown;
  EXPECT_NE(unknown.find("uncertainty_distance, std_dev_method, bootstrap_samples, seed"), std::string::npos);
}

}  // namespace
}  // namespace flexvi::ops
