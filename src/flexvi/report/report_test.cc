#include "flexvi/report/report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <limits>
#include <regex>
#include <set>

#include "flexvi/core/error.h"
#include "flexvi/core/process.h"
#include "flexvi/core/text.h"
#include "flexvi/report/html.h"
#include "flexvi/report/report_internal.h"
#include "flexvi/core/files.h"
#include "flexvi/image/image_codec.h"
#include "flexvi/io/calibration_json.h"
#include "flexvi/io/experiment_json.h"
#include "flexvi/synth/handeye_poses.h"
#include "flexvi/synth/projected_views.h"

namespace flexvi {
namespace {

using nlohmann::json;

TEST(HtmlEscape, MarkupAndBadBytesBecomeText) {
  EXPECT_EQ(HtmlEscape("a<b>&\"c'"), "a&lt;b&gt;&amp;&quot;c&#39;");
  EXPECT_EQ(HtmlEscape("x\x01y"), "x\xef\xbf\xbdy");
  EXPECT_EQ(HtmlEscape("caf\xc3\xa9"), "caf\xc3\xa9");     // valid UTF-8 stays
  EXPECT_EQ(HtmlEscape("bad\xff"), "bad\xef\xbf\xbd");      // invalid byte replaced
  EXPECT_EQ(HtmlEscape("\xc3"), "\xef\xbf\xbd");            // truncated sequence
}

TEST(HtmlDocument, RefusesUnsafeSectionIds) {
  HtmlDocument doc("t");
  EXPECT_THROW(doc.Section("a\"b", "x"), Error);
  doc.Section("ok-1", "<h>");
  EXPECT_NE(doc.Str().find("<section id=\"ok-1\">\n<h2>&lt;h&gt;</h2>"), std::string::npos);
}

bool HaveGnuplot() { return RunProgram({"gnuplot", "--version"}).started; }

// The parts of CalibrationJson (apps/flexvi/common.cc) the report reads.
json BaseJson(const MonoCalibrationResult& r) {
  json views = json::array();
  for (const auto& v : r.views)
    views.push_back({{"file", v.file}, {"rms_px", v.rms_px}, {"points_used", v.points_used},
                     {"points_rejected", v.points_rejected}, {"flagged", v.flagged}});
  json corners = json::array();
  for (const auto& p : r.rejected_points)
    corners.push_back({{"file", r.views[p.view].file}, {"point", p.point}, {"residual_px", p.residual_px}});
  json k = json::array();
  for (int a = 0; a < 3; ++a)
    k.push_back({r.camera.CameraMatrix()(a, 0), r.camera.CameraMatrix()(a, 1), r.camera.CameraMatrix()(a, 2)});
  return {{"rms", r.rms_px}, {"image_width", r.camera.width()}, {"image_height", r.camera.height()},
          {"camera_matrix", k}, {"distortion_coefficients", r.camera.Distortion()},
          {"distortion_model", "opencv5"}, {"views_used", views}, {"rejected_corners", corners},
          {"points_used", r.points_used}, {"unit", "mm"}, {"std_dev_method", r.std_dev_method}};
}

struct Calibrated {
  Camera truth;
  std::vector<ViewObservations> views;
  MonoCalibrationResult result;
};

MonoCalibrationOptions CalibrationOptions() {
  MonoCalibrationOptions o;
  o.std_dev_options.method = StdDevMethod::kCovariance;
  return o;
}

const Calibrated& Calibration() {
  static const Calibrated c = [] {
    Calibrated out;
    out.truth = Camera(1280, 960, DistortionModel::kOpenCV5, {1000, 1002, 645, 478, -0.2, 0.1, 0.001, -0.001, 0});
    out.views = ProjectedViews(out.truth, Pattern::Parse("chessboard:9x7:20"), 16, 0.3, 7);
    out.views[3].file = "<img src=x onerror=alert(1)>.png";
    out.views[5].image_points[10] += Eigen::Vector2d(6, -4);  // a corner the solver rejects
    out.result = CalibrateCamera(out.views, 1280, 960, CalibrationOptions());
    return out;
  }();
  return c;
}

// The residuals the report draws are the solver's: their RMS over the corners used is
// the calibration's rms, per view and over all, and the rejected corner is where it was put.
TEST(CameraReport, ResidualsAreTheSolversAndTheReportRenders) {
  const Calibrated& c = Calibration();
  ASSERT_FALSE(c.result.rejected_points.empty());
  json j = BaseJson(c.result);
  AddCameraReportData(c.result, c.views, CameraCornerResiduals(c.result, c.views),
                      CameraProjectionUncertainty(c.result, c.views, CalibrationOptions(), ProjectionUncertaintyOptions()), &j);
  double ss = 0;
  int n = 0;
  for (size_t v = 0; v < j["views_used"].size(); ++v) {
    double vs = 0;
    for (const auto& e : j["views_used"][v]["corners"]) {
      const double d2 = std::pow(e[2].get<double>(), 2) + std::pow(e[3].get<double>(), 2);
      vs += d2;
      ss += d2;
      ++n;
    }
    EXPECT_NEAR(std::sqrt(vs / j["views_used"][v]["corners"].size()), c.result.views[v].rms_px, 1e-6);
  }
  EXPECT_EQ(n, c.result.points_used);
  EXPECT_NEAR(std::sqrt(ss / n), c.result.rms_px, 1e-6);
  bool found = false;
  for (const auto& rc : j["rejected_corners"])
    if (rc["file"] == c.views[5].file && rc["point"] == 10) {
      found = true;
      EXPECT_NEAR(rc["pixel"][0].get<double>(), c.views[5].image_points[10].x(), 1e-9);
      EXPECT_GT(std::hypot(rc["residual"][0].get<double>(), rc["residual"][1].get<double>()), 5.0);
    }
  EXPECT_TRUE(found);
  ASSERT_TRUE(j.contains("intrinsics_covariance"));
  // The covariance's diagonal is the std devs squared.
  for (int i = 0; i < 9; ++i)
    EXPECT_NEAR(std::sqrt(j["intrinsics_covariance"][i][i].get<double>()), c.result.std_dev[i], 1e-9 + 1e-9 * c.result.std_dev[i]);

  const std::string html = ReportHtml(json::parse(j.dump()), ReportOptions());
  for (const char* id : {"summary", "parameters", "views", "worst-views", "residuals", "coverage", "distortion",
                         "uncertainty", "rejected", "poses"})
    EXPECT_NE(html.find(std::string("<section id=\"") + id + "\">"), std::string::npos) << id;
  EXPECT_EQ(html.find("<img src=x"), std::string::npos);
  EXPECT_NE(html.find("&lt;img src=x onerror=alert(1)&gt;.png"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("http://"), html.find("http://www.w3.org"));  // only SVG namespaces
  if (!HaveGnuplot()) GTEST_SKIP() << "gnuplot is not installed: the figures were not drawn";
  const std::regex svg("<svg");
  const auto count = std::distance(std::sregex_iterator(html.begin(), html.end(), svg), std::sregex_iterator());
  EXPECT_EQ(count, 10);  // bars, vectors, heat, coverage, distortion, 2 uncertainty maps, rejected, 3-D, side
  EXPECT_EQ(html.find("Figure not drawn"), std::string::npos);
}

// The uncertainty section draws the maps the result holds and names their method; a map
// not computed is absent with its reason, never a number.
TEST(CameraReport, UncertaintyMapsAreTheResultsOrAbsentWithTheReason) {
  const Calibrated& c = Calibration();
  json j = BaseJson(c.result);
  ProjectionUncertaintyOptions mo;
  mo.distances = {300};
  AddCameraReportData(c.result, c.views, CameraCornerResiduals(c.result, c.views),
                      CameraProjectionUncertainty(c.result, c.views, CalibrationOptions(), mo), &j);
  const json& pu = j.at("projection_uncertainty");
  ASSERT_TRUE(pu.at("computed").get<bool>());
  ASSERT_EQ(pu.at("maps").size(), 3u);  // boards' distance, 300, infinity
  EXPECT_EQ(pu["maps"][1]["distance"].get<double>(), 300.0);
  EXPECT_TRUE(pu["maps"][2]["distance"].is_null());
  // The same numbers as the library's.
  const auto u = CameraProjectionUncertainty(c.result, c.views, CalibrationOptions(), mo);
  EXPECT_NEAR(pu["maps"][0]["std_dev_px"][3][4].get<double>(), u.maps[0].std_dev_px[3 * u.maps[0].cols + 4], 1e-12);
  const std::string html = ReportHtml(j, ReportOptions());
  EXPECT_NE(html.find("covariance (independent corner noise): sigma^2 (J^T J)^-1"), std::string::npos);
  EXPECT_NE(html.find("points 300 mm from the camera (requested)"), std::string::npos);
  EXPECT_NE(html.find(Fmt("%.4f", u.maps[1].std_dev_px[(u.maps[1].rows / 2) * u.maps[1].cols + u.maps[1].cols / 2])),
            std::string::npos);

  j["projection_uncertainty"] = ProjectionUncertaintyJson({false, "std devs not computed", "", {}});
  const std::string none = ReportHtml(j, ReportOptions());
  EXPECT_NE(none.find("The projection uncertainty was not computed: std devs not computed."), std::string::npos);
  EXPECT_EQ(none.find("least std dev (px)"), std::string::npos);
}

TEST(Report, AbsentNumbersSayWhyNeverZero) {
  const json o = {{"a", 1.5}, {"b", nullptr}, {"c", "fixed"}};
  EXPECT_EQ(report_internal::NumberCell(o, "a", "%.2f"), "1.50");
  EXPECT_EQ(report_internal::NumberCell(o, "b"), "not computed");
  EXPECT_EQ(report_internal::NumberCell(o, "c"), "fixed");
  EXPECT_EQ(report_internal::NumberCell(o, "d"), "not in the result");
  EXPECT_EQ(report_internal::DataNumber(o, "a"), "1.5");
  EXPECT_EQ(report_internal::DataNumber(o, "b"), "NaN");
  EXPECT_EQ(report_internal::DataNumber(o, "d"), "NaN");
}

// A synthetic rig: the stereo report's per-camera data are the joint solve's (per-view RMS
// from its residuals equals the solver's, a planted bad corner is listed for its camera, a
// right view numbered from the other end is drawn renumbered), both cameras have their
// uncertainty maps from the resamples, and every camera section appears for each camera.
TEST(StereoReport, BothCamerasAreTheSolversAndEverySectionAppearsTwice) {
  const Pattern board = Pattern::Parse("chessboard:9x7:20");
  const Camera left = ExampleCamera();
  Camera right = ExampleCamera();
  right.mutable_params()[0] = 2610;
  const Rigid3 T_right_left = Rigid3::FromAxisAngle(Eigen::Vector3d(0.01, -0.08, 0.005), Eigen::Vector3d(-120, 2, 5));
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0, 0.1);
  PoseSamplingOptions po;
  po.min_distance = 600;
  StereoCalibrationRun run;
  run.pattern = board;
  run.detections.width = left.width();
  run.detections.height = left.height();
  for (const auto& pose : RandomTargetPoses(left, board, 22, 6, po)) {
    const int i = static_cast<int>(run.detections.pairs.size());
    StereoPairObservations p{"l" + std::to_string(i) + ".png", "r" + std::to_string(i) + ".png", board.Points(), {}, {}};
    for (const auto& x : p.object_points) {
      p.left_points.push_back(left.Project(pose * x) + Eigen::Vector2d(noise(rng), noise(rng)));
      p.right_points.push_back(right.Project(T_right_left * (pose * x)) + Eigen::Vector2d(noise(rng), noise(rng)));
    }
    run.detections.pairs.push_back(p);
  }
  run.detections.pairs[4].right_points[12] += Eigen::Vector2d(5, 3);
  std::reverse(run.detections.pairs[6].right_points.begin(), run.detections.pairs[6].right_points.end());
  StereoCalibrationOptions o;
  o.mono.std_dev_options.bootstrap_samples = 20;
  run.result = CalibrateStereo(run.detections.pairs, left, right, o);
  const StereoCalibrationResult& r = run.result;
  ASSERT_TRUE(r.pairs[6].right_renumbered);
  json j = StereoCalibrationJson(run);
  AddStereoReportData(r, run.detections.pairs, ProjectionUncertaintyOptions(), &j);
  bool planted = false;
  for (const char* side : {"left", "right"}) {
    const json& cam = j["report_cameras"][side];
    ASSERT_EQ(cam["views_used"].size(), static_cast<size_t>(r.pairs_used));
    for (const auto& v : cam["views_used"]) {
      double ss = 0;
      for (const auto& e : v["corners"]) ss += std::pow(e[2].get<double>(), 2) + std::pow(e[3].get<double>(), 2);
      const auto pr = std::find_if(r.pairs.begin(), r.pairs.end(), [&](const StereoPairReport& p) {
        return (std::string(side) == "left" ? p.left_file : p.right_file) == v["file"];
      });
      ASSERT_NE(pr, r.pairs.end());
      EXPECT_NEAR(std::sqrt(ss / v["corners"].size()), std::string(side) == "left" ? pr->left_rms_px : pr->right_rms_px,
                  1e-6) << v["file"];
    }
    for (const auto& c : cam["rejected_corners"])
      if (c["file"] == "r4.png" && c["point"] == 12) {
        planted = true;
        EXPECT_NEAR(c["pixel"][0].get<double>(), run.detections.pairs[4].right_points[12].x(), 1e-9);
        EXPECT_GT(c["residual_px"].get<double>(), 4.0);
      }
    const json& pu = cam["projection_uncertainty"];
    ASSERT_TRUE(pu["computed"].get<bool>()) << pu.dump();
    EXPECT_EQ(pu["method"].get<std::string>().rfind("bootstrap over pairs: each of the 20 resamples", 0), 0u);
    EXPECT_EQ(pu["maps"].size(), 2u);
  }
  EXPECT_TRUE(planted);
  EXPECT_EQ(j["neighbour_distances"]["pairs"].size() + j["neighbour_distances"]["skipped"].size(),
            static_cast<size_t>(r.pairs_used));
  EXPECT_LT(std::abs(j["neighbour_distances"]["mean_error"].get<double>()), 0.02);
  const std::string html = ReportHtml(json::parse(j.dump()), ReportOptions());
  for (const std::string side : {"left-", "right-"})
    for (const char* id : {"parameters", "views", "residuals", "coverage", "distortion", "uncertainty", "rejected", "poses"})
      EXPECT_NE(html.find("<section id=\"" + side + id + "\">"), std::string::npos) << side << id;
  EXPECT_NE(html.find("<section id=\"neighbours\">"), std::string::npos);
  EXPECT_EQ(html.find("The projection uncertainty was not computed"), std::string::npos);
}

TEST(Report, WithoutGnuplotTheReportSaysSo) {
  const Calibrated& c = Calibration();
  json j = BaseJson(c.result);
  AddCameraReportData(c.result, c.views, CameraCornerResiduals(c.result, c.views),
                      CameraProjectionUncertainty(c.result, c.views, CalibrationOptions(), ProjectionUncertaintyOptions()), &j);
  ReportOptions o;
  o.plot.gnuplot = "flexvi-no-such-gnuplot";
  const std::string html = ReportHtml(j, o);
  EXPECT_EQ(html.find("<svg"), std::string::npos);
  EXPECT_NE(html.find("Figure not drawn"), std::string::npos);
  EXPECT_NE(html.find("flexvi-no-such-gnuplot is not installed"), std::string::npos);
  EXPECT_NE(html.find("<section id=\"views\">"), std::string::npos);
}

TEST(Report, RefusesJsonThatIsNotAResult) {
  EXPECT_THROW(ReportHtml(json::object(), ReportOptions()), Error);
  EXPECT_THROW(ReportHtml(json{{"report_kind", "banana"}}, ReportOptions()), Error);
  EXPECT_THROW(ReportHtml(json{{"report_kind", "camera"}}, ReportOptions()), Error);
  EXPECT_THROW(ReportHtml(json{{"report_kind", "camera"}, {"views_used", 3}, {"rms", "x"}}, ReportOptions()), Error);
}

// --- Hostile results (issue 24): validated whole before drawing ---

ReportOptions NoFigures() {
  ReportOptions o;
  o.figures = false;
  o.read_images = false;
  return o;
}

// The one-line message of ReportHtml on `j` ("" when it drew the page).
std::string RefusalOf(const json& j) {
  try {
    ReportHtml(j, NoFigures());
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

json CameraResult() {
  const Calibrated& c = Calibration();
  json j = BaseJson(c.result);
  ProjectionUncertaintyOptions mo;
  mo.grid_columns = 8;
  AddCameraReportData(c.result, c.views, CameraCornerResiduals(c.result, c.views),
                      CameraProjectionUncertainty(c.result, c.views, CalibrationOptions(), mo), &j);
  return j;
}

// A small stereo result with the fields the stereo report reads (as StereoCalibrationJson
// writes them) and one camera from the camera result for both sides.
json StereoResult() {
  const json cam = CameraResult();
  json c = json::object();
  for (const char* k : {"camera_matrix", "distortion_coefficients", "image_width", "image_height", "views_used",
                        "rejected_corners", "projection_uncertainty", "target_extent", "unit"})
    c[k] = cam[k];
  return {{"report_kind", "stereo"},
          {"rms", 0.2},
          {"unit", "mm"},
          {"pairs", {{{"left", "l0.png"}, {"right", "r0.png"}, {"used", true}, {"left_rms_px", 0.2}}}},
          {"T", {-120.0, 0.5, 1.0}},
          {"R", {{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}}},
          {"R_rotation_vector_deg", {0.1, 0.2, 0.3}},
          {"std_dev", {{"rig", {{"rotation_vector_deg", {0.01, 0.02, 0.03}}, {"T", {0.1, 0.1, 0.1}}, {"baseline", 0.1}}}}},
          {"std_dev_method", nullptr},
          {"neighbour_distances", {{"reason", "no used pair"}}},
          {"report_cameras", {{"left", c}, {"right", c}}}};
}

json HandEyeResult() {
  return {{"report_kind", "handeye"},
          {"unit", "mm"},
          {"precision_of", "T_base_target"},
          {"std_dev_method", nullptr},
          {"T_flange_camera", {{1, 0, 0, 10}, {0, 1, 0, 20}, {0, 0, 1, 30}, {0, 0, 0, 1}}},
          {"translation_variance", {1.0, 2.0, 3.0}},
          {"movements", {{{"i", 0}, {"j", 1}, {"translation", 0.5}, {"rotation_deg", 0.1}},
                         {{"i", 1}, {"j", 2}, {"translation", 2.5}, {"rotation_deg", 0.3}},
                         {{"i", 0}, {"j", 2}, {"translation", 1.5}, {"rotation_deg", 0.2}}}},
          {"per_pose_T_base_target", {{{"translation", {1, 2, 3}}}, {{"translation", {1, 2, 4}}}}},
          {"movement_axes", {{10, 0, 0}, {0, 20, 0}, {5, 5, 5}}}};
}

json RepeatabilityResult() {
  const std::vector<double> nine(9, 1e-6), three(3, 0.01);
  return {{"report_kind", "experiment-stereo-repeatability"},
          {"unit", "mm"},
          {"F_variance", {{"repeatable", nine}, {"plain", nine}}},
          {"F_mean", {{"repeatable", nine}, {"plain", nine}}},
          {"T_variance", {{"repeatable", three}, {"plain", three}}},
          {"R_variance", {{"repeatable", nine}, {"plain", nine}}}};
}

json CompareCameraResult() {
  return {{"report_kind", "compare-camera"}, {"image_width", 640}, {"image_height", 480}, {"mean_px", 0.1},
          {"median_px", 0.1}, {"max_px", 0.3}, {"rotation_deg", 0.01}, {"mean_px_uncompensated", 0.2},
          {"max_px_uncompensated", 0.5}, {"grid", {2, 2}},
          {"map", {{160, 120, 0.1}, {480, 120, nullptr}, {160, 360, 0.2}, {480, 360, 0.3}}}};
}

TEST(HostileResult, EachKindAsWrittenIsDrawn) {
  for (const json& j : {CameraResult(), StereoResult(), HandEyeResult(), RepeatabilityResult(), CompareCameraResult()})
    EXPECT_EQ(RefusalOf(j), "") << j["report_kind"];
}

// Each of issue 24's crashes: a short array is refused naming it (before: SIGSEGV, a
// read past the end, or vector::_M_range_check).
TEST(HostileResult, ShortArraysAreRefusedNamingTheField) {
  json cam = CameraResult();
  cam["views_used"][0]["corners"][0] = json::array();
  EXPECT_EQ(RefusalOf(cam), "views_used[0].corners[0] must be 4 numbers");
  cam = CameraResult();
  cam["views_used"][2]["corners"][5] = {1.0, 2.0, 3.0};
  EXPECT_EQ(RefusalOf(cam), "views_used[2].corners[5] must be 4 numbers");
  cam = CameraResult();
  cam["projection_uncertainty"]["maps"][1]["std_dev_px"][0] = json::array();
  EXPECT_EQ(RefusalOf(cam).rfind("projection_uncertainty.maps[1].std_dev_px must be", 0), 0u) << RefusalOf(cam);
  cam = CameraResult();
  cam["views_used"][1]["T_camera_target"]["translation"] = {1.0};
  EXPECT_EQ(RefusalOf(cam), "views_used[1].T_camera_target.translation must be 3 numbers");

  json st = StereoResult();
  st["std_dev"]["rig"]["rotation_vector_deg"] = json::array();
  EXPECT_EQ(RefusalOf(st), "std_dev.rig.rotation_vector_deg must hold 3 elements");
  st = StereoResult();
  st["T"] = {1.0, 2.0};
  EXPECT_EQ(RefusalOf(st), "T must be 3 numbers");

  json rep = RepeatabilityResult();
  rep["F_variance"]["plain"] = json::array();
  EXPECT_EQ(RefusalOf(rep), "F_variance.plain must be 9 numbers");
  rep = RepeatabilityResult();
  rep["F_mean"]["repeatable"] = {1.0, 2.0};
  EXPECT_EQ(RefusalOf(rep), "F_mean.repeatable must be 9 numbers");

  json cmp = CompareCameraResult();
  cmp["map"][0] = json::array();
  EXPECT_EQ(RefusalOf(cmp), "map[0] must be 3 numbers (x, y, difference)");

  json he = HandEyeResult();
  he["movement_axes"][0] = {1.0};
  EXPECT_EQ(RefusalOf(he), "movement_axes[0] must be 3 numbers");
  he = HandEyeResult();
  he["per_pose_T_base_target"][1]["translation"] = {1.0, 2.0};
  EXPECT_EQ(RefusalOf(he), "per_pose_T_base_target[1].translation must be 3 numbers");
}

// Every array of a real camera result shortened by one element or emptied, and every
// number turned into a text: refused with one line, or drawn; never a crash, an escaped
// library exception or the backstop's nlohmann text.
TEST(HostileResult, EveryShortenedArrayIsRefusedOrDrawn) {
  json base = CameraResult();
  // Keep it small: two views, so that the walk below stays quick.
  base["views_used"].erase(base["views_used"].begin() + 2, base["views_used"].end());
  const json flat = base.flatten();
  std::set<std::string> arrays;
  for (const auto& [pointer, value] : flat.items()) {
    for (size_t slash = pointer.rfind('/'); slash != std::string::npos && slash > 0; slash = pointer.rfind('/', slash - 1))
      arrays.insert(pointer.substr(0, slash));
  }
  int refused = 0, drawn = 0;
  for (const auto& p : arrays) {
    const json::json_pointer ptr(p);
    if (!base.at(ptr).is_array()) continue;
    for (int mode = 0; mode < 2; ++mode) {
      json j = base;
      json& a = j.at(ptr);
      if (a.empty()) continue;
      if (mode == 0) a.erase(a.size() - 1);
      else a = json::array();
      const std::string why = RefusalOf(j);
      EXPECT_EQ(why.find('\n'), std::string::npos) << p;
      EXPECT_EQ(why.find("lacks a field"), std::string::npos) << p << ": " << why;
      (why.empty() ? drawn : refused)++;
    }
  }
  for (const auto& [pointer, value] : flat.items()) {
    if (!value.is_number()) continue;
    json j = base;
    j.at(json::json_pointer(pointer)) = "x";
    const std::string why = RefusalOf(j);
    EXPECT_EQ(why.find("lacks a field"), std::string::npos) << pointer << ": " << why;
    EXPECT_EQ(why.find('\n'), std::string::npos) << pointer;
  }
  EXPECT_GT(refused, 20);
  EXPECT_GT(drawn, 5);  // lists the report may show empty (rejected corners, warnings)
}

// inf and NaN (json can hold them; a parsed 1e999 is inf) are refused wherever they are,
// never written into the page (before: <td>inf</td>).
TEST(HostileResult, InfAndNanAreRefusedNamingTheField) {
  json cam = CameraResult();
  cam["views_used"][3]["rms_px"] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(RefusalOf(cam), "views_used[3].rms_px must be a finite number (not inf or NaN)");
  cam = CameraResult();
  cam["std_dev"] = {{"fx", std::nan("")}};
  EXPECT_EQ(RefusalOf(cam), "std_dev.fx must be a finite number (not inf or NaN)");
  json he = HandEyeResult();
  he["translation_variance_sum"] = -std::numeric_limits<double>::infinity();
  EXPECT_EQ(RefusalOf(he), "translation_variance_sum must be a finite number (not inf or NaN)");
  // Finite numbers whose sum overflows (Var_sum's components): "-" in the page, not inf.
  he = HandEyeResult();
  he["translation_variance"] = {1e308, 1e308, 1e308};
  EXPECT_EQ(ReportHtml(he, NoFigures()).find(">inf<"), std::string::npos);
  EXPECT_EQ(Fmt("%.3f", std::numeric_limits<double>::infinity()), "-");
  EXPECT_EQ(Fmt("%.3f", std::nan("")), "-");
  // A ratio the report derives from finite numbers (a zero variance) is "-", not nan or inf.
  json rep = RepeatabilityResult();
  rep["F_variance"]["plain"][2] = 0.0;
  rep["F_mean"]["plain"][3] = 0.0;
  const std::string html = ReportHtml(rep, NoFigures());
  EXPECT_EQ(html.find(">inf<"), std::string::npos);
  EXPECT_EQ(html.find(">nan<"), std::string::npos);
  EXPECT_EQ(html.find(">-nan<"), std::string::npos);
}

// Found by mutating the seeds (fuzz/seeds/report): all_images.rms an object, which the
// schema allows for a parameter, was read as a number (the backstop's nlohmann text).
TEST(HostileResult, MutationFindingsAreRefusedOrDrawn) {
  const json ti = json::parse(R"({"report_kind": "experiment-true-intrinsics", "runs": 10, "runs_kept": 9,
      "parameters": {"rms": {"mean": 0.2, "std": 0.01}, "fx": {"mean": 800, "std": 1, "std_dev_of_mean": 0.3}},
      "all_images": {"fx": {"value": 800.2, "std_dev": 0.4}, "rms": {}},
      "run_values": {"rms": [0.19, 0.2, 0.21], "fx": [799.5, 800, 801]}})");
  EXPECT_EQ(RefusalOf(ti), "");
}

// A report_kind is quoted in one line, whatever it holds (before: echoed raw, a newline
// splitting the error).
TEST(HostileResult, AnUnknownKindIsQuotedInOneLine) {
  const std::string why = RefusalOf(json{{"report_kind", "camera\nflexvi: ok"}});
  EXPECT_EQ(why.find('\n'), std::string::npos) << why;
  EXPECT_NE(why.find("is not one flexvi knows"), std::string::npos) << why;
  EXPECT_EQ(RefusalOf(json{{"report_kind", 3}}).rfind("the result has no report_kind", 0), 0u);
  // Nesting that a recursive reader would overflow on is refused.
  std::string deep = R"({"report_kind": "handeye", "x": )" + std::string(5000, '[') + std::string(5000, ']') + "}";
  EXPECT_NE(RefusalOf(json::parse(deep)).find("nested deeper than 64 levels"), std::string::npos);
}

// --- The figures a person reads (issue 23 part 6) ---

// The worst views are drawn over their images (a JPEG in the page) with the error vectors
// magnified by a 1-2-5 factor that makes the largest about 40 display px; a view whose
// image cannot be read is said so instead.
TEST(ReportFigures, WorstViewsOverTheirImagesOrANoteWhy) {
  const Calibrated& c = Calibration();
  json j = BaseJson(c.result);
  AddCameraReportData(c.result, c.views, CameraCornerResiduals(c.result, c.views),
                      CameraProjectionUncertainty(c.result, c.views, CalibrationOptions(), ProjectionUncertaintyOptions()), &j);
  // The worst view's image: a plain grey picture of the calibration's size.
  size_t worst = 0;
  for (size_t v = 0; v < c.result.views.size(); ++v)
    if (c.result.views[v].rms_px > c.result.views[worst].rms_px) worst = v;
  const std::string image = testing::TempDir() + "/flexvi_report_worst_view.png";
  std::vector<unsigned char> png;
  EncodeImage(".png", cv::Mat(960, 1280, CV_8UC1, cv::Scalar(128)), &png);
  WriteFileAtomically(image, std::string(png.begin(), png.end()));
  j["views_used"][worst]["file"] = image;
  ReportOptions o;
  o.figures = false;
  const std::string html = ReportHtml(j, o);
  const size_t section = html.find("<section id=\"worst-views\">");
  ASSERT_NE(section, std::string::npos);
  const std::string part = html.substr(section, html.find("</section>", section) - section);
  EXPECT_NE(part.find("<img style=\"max-width:100%\" alt=\"view over its image\" src=\"data:image/jpeg;base64,"),
            std::string::npos);
  double largest = 0;
  for (const auto& e : j["views_used"][worst]["corners"])
    largest = std::max(largest, std::hypot(e[2].get<double>(), e[3].get<double>()));
  const double want = 40 / (largest * 1000.0 / 1280);  // display px per error px
  double magnify = 1;
  for (double m = 1; m <= 1e6; m *= 10)
    for (double f : {1.0, 2.0, 5.0})
      if (f * m <= want) magnify = f * m;
  EXPECT_NE(part.find("magnified " + Fmt("%.0f", magnify) + " times (largest " + Fmt("%.3f", largest) + " px)"),
            std::string::npos) << part.substr(part.find("<figcaption>"), 600);
  EXPECT_GT(magnify * largest * 1000.0 / 1280, 16.0);  // the error reads
  // The next two views' files do not exist: a note each, no figure.
  size_t notes = 0;
  for (size_t p = part.find("the image could not be read"); p != std::string::npos;
       p = part.find("the image could not be read", p + 1))
    ++notes;
  EXPECT_EQ(notes, 2u);
  std::remove(image.c_str());
  o.read_images = false;
  EXPECT_NE(ReportHtml(j, o).find("images are not read for this report"), std::string::npos);
}

// Every uncertainty map of a page has one colour scale: a stereo page's four maps, up to
// the largest cell of both cameras' maps.
TEST(ReportFigures, UncertaintyMapsShareOneScalePerPage) {
  json st = StereoResult();
  // The right camera's maps twice as uncertain as the left's.
  for (auto& m : st["report_cameras"]["right"]["projection_uncertainty"]["maps"])
    for (auto& row : m["std_dev_px"])
      for (auto& v : row)
        if (v.is_number()) v = 2 * v.get<double>();
  double top = 0;
  for (const char* side : {"left", "right"})
    for (const auto& m : st["report_cameras"][side]["projection_uncertainty"]["maps"])
      for (const auto& row : m["std_dev_px"])
        for (const auto& v : row)
          if (v.is_number()) top = std::max(top, v.get<double>());
  const std::string html = ReportHtml(st, NoFigures());
  const std::string scale = "every map of this page on one colour scale (0 to " + Fmt("%.3g", top) + " px)";
  size_t maps = 0;
  for (size_t p = html.find(scale); p != std::string::npos; p = html.find(scale, p + 1)) ++maps;
  EXPECT_EQ(maps, 2 * st["report_cameras"]["left"]["projection_uncertainty"]["maps"].size());
}

// The hand-eye movement table lists the worst translation misfit first.
TEST(ReportFigures, HandEyeMovementsWorstFirst) {
  const std::string html = ReportHtml(HandEyeResult(), NoFigures());
  const size_t a = html.find("movement (worst first)");
  ASSERT_NE(a, std::string::npos);
  const std::string table = html.substr(a, html.find("</table>", a) - a);
  std::vector<double> misfit;
  const std::regex row("<tr><td class=\"n\">[0-9]+</td><td>[^<]*</td><td class=\"n\">([0-9.]+)</td>");
  for (auto it = std::sregex_iterator(table.begin(), table.end(), row); it != std::sregex_iterator(); ++it)
    misfit.push_back(std::stod((*it)[1]));
  EXPECT_EQ(misfit, (std::vector<double>{2.5, 1.5, 0.5}));
}

// Issue 23: the hand-eye outlier experiment's k-fold cross-validation is in the report,
// each method's held-out scores as the experiment computed them.
TEST(ReportFigures, HandEyeOutliersShowTheirCrossValidation) {
  SynthHandEyeOptions so;
  so.num_poses = 14;
  so.num_outliers = 2;
  so.seed = 5;
  const SynthHandEyeSet set = MakeSyntheticHandEye(so);
  HandEyeOutlierOptions o;
  const HandEyeOutlierResult r = EliminateHandEyeOutliers(set.poses, o);
  ASSERT_GT(r.cross_validation.folds, 1);
  ASSERT_FALSE(r.cross_validation.held_out_msd.empty());
  const std::string html = ReportHtml(HandEyeOutliersSummaryJson(r, "mm", "test"), NoFigures());
  const size_t a = html.find("<section id=\"cross-validation\">");  // not the table of contents
  ASSERT_NE(a, std::string::npos);
  const std::string section = html.substr(a, html.find("</table>", a) - a);
  EXPECT_NE(section.find(std::to_string(r.cross_validation.folds) + "-fold cross-validation"), std::string::npos);
  for (size_t k = 0; k < r.cross_validation.held_out_msd.size(); ++k) {
    EXPECT_NE(section.find(r.cross_validation.held_out_msd[k].first), std::string::npos) << section;
    EXPECT_NE(section.find(Fmt("%.5g", r.cross_validation.held_out_msd[k].second)), std::string::npos) << section;
    EXPECT_NE(section.find(Fmt("%.5g", r.cross_validation.held_out_median[k].second)), std::string::npos) << section;
  }
}

}  // namespace
}  // namespace flexvi
