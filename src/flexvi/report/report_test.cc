#include "flexvi/report/report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <regex>

#include "flexvi/core/error.h"
#include "flexvi/core/process.h"
#include "flexvi/report/html.h"
#include "flexvi/report/report_internal.h"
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

const Calibrated& Calibration() {
  static const Calibrated c = [] {
    Calibrated out;
    out.truth = Camera(1280, 960, DistortionModel::kOpenCV5, {1000, 1002, 645, 478, -0.2, 0.1, 0.001, -0.001, 0});
    out.views = ProjectedViews(out.truth, Pattern::Parse("chessboard:9x7:20"), 16, 0.3, 7);
    out.views[3].file = "<img src=x onerror=alert(1)>.png";
    out.views[5].image_points[10] += Eigen::Vector2d(6, -4);  // a corner the solver rejects
    MonoCalibrationOptions o;
    o.std_dev_options.method = StdDevMethod::kCovariance;
    out.result = CalibrateCamera(out.views, 1280, 960, o);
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
  AddCameraReportData(c.result, c.views, &j);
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
  for (const char* id : {"summary", "parameters", "views", "residuals", "coverage", "distortion", "uncertainty",
                         "rejected", "poses"})
    EXPECT_NE(html.find(std::string("<section id=\"") + id + "\">"), std::string::npos) << id;
  EXPECT_EQ(html.find("<img src=x"), std::string::npos);
  EXPECT_NE(html.find("&lt;img src=x onerror=alert(1)&gt;.png"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("http://"), html.find("http://www.w3.org"));  // only SVG namespaces
  if (!HaveGnuplot()) GTEST_SKIP() << "gnuplot is not installed: the figures were not drawn";
  const std::regex svg("<svg");
  const auto count = std::distance(std::sregex_iterator(html.begin(), html.end(), svg), std::sregex_iterator());
  EXPECT_EQ(count, 9);   // bars, vectors, heat, coverage, distortion, uncertainty, rejected, 3-D, side
  EXPECT_EQ(html.find("Figure not drawn"), std::string::npos);
}

// The projection uncertainty is the covariance propagated: for a pinhole camera with only
// cx uncertain, every pixel's uncertainty is exactly sigma_cx.
TEST(CameraReport, ProjectionStdDevIsTheCovariancePropagated) {
  const Camera cam(640, 480, DistortionModel::kOpenCV5, {500, 500, 320, 240, 0, 0, 0, 0, 0});
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(kNumIntrinsics, kNumIntrinsics);
  cov(2, 2) = 0.25;
  const auto g = report_internal::ProjectionStdDevGrid(cam, cov, 8, 6, false);
  for (const auto& row : g)
    for (double v : row) EXPECT_NEAR(v, 0.5, 1e-6);
  // fx alone: the x error grows with the distance from cx, sigma_fx |x - cx| / fx.
  cov.setZero();
  cov(0, 0) = 4.0;
  const auto f = report_internal::ProjectionStdDevGrid(cam, cov, 8, 6, false);
  EXPECT_NEAR(f[0][0], 2.0 * std::abs(40.0 - 320) / 500, 1e-5);
  EXPECT_NEAR(f[3][4], 2.0 * std::abs(360.0 - 320) / 500, 1e-5);
  // cx alone, the frame's rotation removed: a principal-point shift is nearly a turn of the
  // camera (a turn by theta about y moves x by f theta (1 + (x/f)^2)), so what remains near
  // the centre is about 0.5 px times the mean (x/f)^2 over the image, 0.5 * 0.14: far below
  // the 0.5 px without the rotation, and it grows outwards.
  cov.setZero();
  cov(2, 2) = 0.25;
  const auto c = report_internal::ProjectionStdDevGrid(cam, cov, 8, 6, true);
  EXPECT_LT(c[3][4], 0.1);
  EXPECT_GT(c[0][0], c[3][4]);
  EXPECT_LT(c[0][0], 0.5);
}

TEST(Report, WithoutGnuplotTheReportSaysSo) {
  const Calibrated& c = Calibration();
  json j = BaseJson(c.result);
  AddCameraReportData(c.result, c.views, &j);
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

}  // namespace
}  // namespace flexvi
