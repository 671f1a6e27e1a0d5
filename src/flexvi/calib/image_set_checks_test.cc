#include "flexvi/calib/image_set_checks.h"

#include <gtest/gtest.h>

#include "flexvi/synth/projected_views.h"

namespace flexvi {
namespace {

const Pattern kBoard = Pattern::Parse("chessboard:9x7:20");

// Corners on a known grid: x 400..1300, y 50..1000 px every 10 px on a 1360 x 1024 image.
TEST(CoverageTest, ReportsTheEmptyBordersAndCorners) {
  ViewObservations v;
  for (int y = 50; y <= 1000; y += 10)
    for (int x = 400; x <= 1300; x += 10) {
      v.image_points.emplace_back(x, y);
      v.object_points.emplace_back(0, 0, 0);
    }
  const ImageCoverage c = MeasureCoverage({v}, 1360, 1024);
  EXPECT_EQ(c.min_x, 400);
  EXPECT_EQ(c.max_x, 1300);
  EXPECT_EQ(c.min_y, 50);
  EXPECT_EQ(c.max_y, 1000);
  // Columns 2..9 of the 10 x 10 grid (x from 272 px), every row.
  EXPECT_DOUBLE_EQ(c.cells_covered, 0.8);
  EXPECT_FALSE(c.corner_covered[0]);  // top-left: x < 204 px holds nothing
  EXPECT_TRUE(c.corner_covered[1]);
  EXPECT_FALSE(c.corner_covered[2]);
  EXPECT_TRUE(c.corner_covered[3]);
  // The left strip (400 px, 29%) and the two left corner regions; the other borders' strips
  // (59, 50 and 23 px, below 8%) are not warned about.
  ASSERT_EQ(c.warnings.size(), 2u);
  EXPECT_NE(c.warnings[0].find("left of x = 400 px"), std::string::npos) << c.warnings[0];
  EXPECT_NE(c.warnings[1].find("top-left, bottom-left"), std::string::npos) << c.warnings[1];
}

std::vector<ViewObservations> Named(std::vector<ViewObservations> views, const std::string& stem) {
  for (size_t i = 0; i < views.size(); ++i) views[i].file = "/data/" + stem + std::to_string(100 + i) + ".png";
  return views;
}

// Two cameras' images in one set (named cam1_*, cam2_*) are told apart; one camera's
// images under two names are not.
TEST(MixedCamerasTest, TellsTwoCamerasFromOne) {
  const Camera a = ExampleCamera();
  Camera b = ExampleCamera();
  b.mutable_params()[0] = b.mutable_params()[1] = 2540;  // another lens: f 2.3% shorter,
  b.mutable_params()[2] = 660;                           // its centre 24 px to the left
  b.mutable_params()[4] = -0.05;
  auto one = Named(ProjectedViews(a, kBoard, 12, 0.1, 3), "cam1_");
  // Different frame numbers under the two names: only the data can tell.
  auto two = Named(ProjectedViews(b, kBoard, 12, 0.1, 4), "cam2_");
  auto same = Named(ProjectedViews(a, kBoard, 12, 0.1, 4), "cam2_");
  for (auto* set : {&two, &same})
    for (auto& v : *set) v.file.replace(v.file.find("_1"), 2, "_2");  // cam2_200 ... cam2_211
  std::vector<ViewObservations> mixed = one, single = one;
  mixed.insert(mixed.end(), two.begin(), two.end());
  single.insert(single.end(), same.begin(), same.end());
  const MonoCalibrationOptions o;
  const auto pooled_mixed = CalibrateCamera(mixed, a.width(), a.height(), o);
  const auto pooled_single = CalibrateCamera(single, a.width(), a.height(), o);
  const auto m = CheckMixedCameras(mixed, a.width(), a.height(), pooled_mixed, o);
  const auto s = CheckMixedCameras(single, a.width(), a.height(), pooled_single, o);
  std::printf("mixed: pooled rms %.4f, groups %.4f; single: %.4f, %.4f\n", m.pooled_rms_px, m.groups_rms_px,
              s.pooled_rms_px, s.groups_rms_px);
  EXPECT_TRUE(m.checked);
  EXPECT_TRUE(m.looks_mixed) << m.warning;
  EXPECT_NE(m.warning.find("'cam1_'"), std::string::npos) << m.warning;
  EXPECT_TRUE(s.checked);
  EXPECT_FALSE(s.looks_mixed) << s.warning;
  EXPECT_EQ(s.shared_numbers, 0);
  // The same frame numbers under two names (a rig's pairs): warned about whatever the data.
  const auto paired = Named(ProjectedViews(a, kBoard, 12, 0.1, 4), "cam2_");
  std::vector<ViewObservations> rig = one;
  rig.insert(rig.end(), paired.begin(), paired.end());
  const auto pr = CheckMixedCameras(rig, a.width(), a.height(), CalibrateCamera(rig, a.width(), a.height(), o), o);
  EXPECT_EQ(pr.shared_numbers, 12);
  EXPECT_TRUE(pr.looks_mixed);
  EXPECT_NE(pr.warning.find("12 frame numbers under both names"), std::string::npos) << pr.warning;
  // One name: nothing to compare.
  EXPECT_FALSE(CheckMixedCameras(one, a.width(), a.height(), pooled_single, o).checked);
}

}  // namespace
}  // namespace flexvi
