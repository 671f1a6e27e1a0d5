// The comparison reports (compare camera, compare stereo): the projection difference over the
// image, the rectification difference, and the result JSON they draw.
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "flexvi/report/figures.h"
#include "flexvi/report/report_internal.h"

namespace flexvi {

using report_internal::json;

namespace {

json DifferenceMap(const ProjectionDifference& d) {
  json map = json::array();
  for (size_t i = 0; i < d.pixels.size(); ++i)
    map.push_back({d.pixels[i].x(), d.pixels[i].y(),
                   std::isfinite(d.difference_px[i]) ? json(d.difference_px[i]) : json(nullptr)});
  return map;
}

json DifferenceFigures(const ProjectionDifference& d) {
  json r = json::array();
  for (int a = 0; a < 3; ++a) r.push_back({d.R_b_a(a, 0), d.R_b_a(a, 1), d.R_b_a(a, 2)});
  return {{"mean_px", d.mean_px}, {"median_px", d.median_px}, {"max_px", d.max_px}, {"rms_px", d.rms_px},
          {"mean_px_uncompensated", d.mean_px_uncompensated}, {"max_px_uncompensated", d.max_px_uncompensated},
          {"rotation_deg", d.rotation_deg}, {"R_b_a", r}, {"pixels_compared", d.pixels_compared},
          {"grid", {d.cols, d.rows}}, {"map", DifferenceMap(d)}};
}

}  // namespace

json CameraDifferenceJson(const ProjectionDifference& d, const Camera& a, const std::string& a_name,
                          const std::string& b_name) {
  json j = DifferenceFigures(d);
  j["report_kind"] = "compare-camera";
  j["a"] = a_name;
  j["b"] = b_name;
  j["image_width"] = a.width();
  j["image_height"] = a.height();
  j["method"] = "rays of a grid of pixels unprojected by both cameras; the rotation best aligning A's rays with "
                "B's fitted (Kabsch); difference |project_B(R_b_a unproject_A(q)) - q| per pixel q (as mrcal's "
                "show-projection-diff, points at infinity)";
  return j;
}

json StereoDifferenceJson(const StereoDifference& d, const StereoRig& a, const std::string& a_name,
                          const std::string& b_name, const std::string& unit) {
  json shifts = json::array();
  for (const bool left : {true, false}) {
    const auto& grid = left ? d.left : d.right;
    const auto& s = left ? d.rectified_left_shift : d.rectified_right_shift;
    json side = json::array();
    for (size_t i = 0; i < grid.pixels.size() && i < s.size(); ++i)
      side.push_back({grid.pixels[i].x(), grid.pixels[i].y(), std::isfinite(s[i].x()) ? json(s[i].x()) : json(nullptr),
                      std::isfinite(s[i].y()) ? json(s[i].y()) : json(nullptr)});
    shifts.push_back(side);
  }
  return {{"report_kind", "compare-stereo"},
          {"a", a_name},
          {"b", b_name},
          {"unit", unit},
          {"image_width", a.left.width()},
          {"image_height", a.left.height()},
          {"baseline_a", d.baseline_a},
          {"baseline_b", d.baseline_b},
          {"baseline_difference", d.baseline_b - d.baseline_a},
          {"rotation_difference_deg", d.rotation_deg},
          {"translation_direction_difference_deg", d.translation_direction_deg},
          {"translation_difference", {d.translation_difference.x(), d.translation_difference.y(), d.translation_difference.z()}},
          {"left", DifferenceFigures(d.left)},
          {"right", DifferenceFigures(d.right)},
          {"rectification", {{"mean_px", d.rectified_mean_px}, {"max_px", d.rectified_max_px},
                             {"mean_abs_dy_px", d.rectified_mean_abs_dy_px}, {"max_abs_dy_px", d.rectified_max_abs_dy_px},
                             {"shifts_left_right", shifts},
                             {"definition", "rectified pixel under B minus under A, for the same original pixel"}}}};
}

namespace report_internal {

namespace {

void DifferenceMapFigure(HtmlDocument* doc, const json& d, int w, int h, const std::string& caption,
                         const ReportOptions& o) {
  const auto grid = d.at("grid").get<std::vector<int>>();
  std::ostringstream s;
  s.precision(8);
  for (const auto& c : d.at("map"))
    if (c[2].is_number())
      s << c[0].get<double>() << " " << c[1].get<double>() << " " << 0.5 * w / grid.at(0) << " " << 0.5 * h / grid.at(1)
        << " " << c[2].get<double>() << "\n";
  std::ostringstream g;
  g << ImageAxes(w, h) << "set palette defined (0 '#ffffff', 0.3 '#fdae61', 1 '#a50026')\nset cblabel 'px'\n"
    << "set cbrange [0:*]\nplot 'diff.dat' using 1:2:3:4:5 with boxxyerror fs solid 1.0 noborder lc palette notitle\n";
  AddFigure(doc, g.str(), {{"diff.dat", s.str()}}, caption, o);
}

std::vector<std::string> DifferenceRow(const std::string& name, const json& d) {
  return {name, Fmt("%.4f", d.at("mean_px").get<double>()), Fmt("%.4f", d.at("median_px").get<double>()),
          Fmt("%.4f", d.at("max_px").get<double>()), Fmt("%.5f", d.at("rotation_deg").get<double>()),
          Fmt("%.4f", d.at("mean_px_uncompensated").get<double>()),
          Fmt("%.4f", d.at("max_px_uncompensated").get<double>())};
}

const std::vector<std::string> kDifferenceHeader = {"", "mean (px)", "median (px)", "max (px)", "fitted rotation (deg)",
                                                    "mean, rotation not fitted (px)", "max, not fitted (px)"};

const char kMethodNote[] =
    "Each pixel of a grid is unprojected by both calibrations; the rotation that best aligns A's rays with B's is "
    "fitted (a small turn of the camera frame trades with the principal point), and the map shows, per pixel, "
    "how far B projects A's rotated ray from it: the difference no rotation of the camera explains (mrcal's "
    "show-projection-diff, points at infinity).";

}  // namespace

void CompareCameraReport(HtmlDocument* doc, const json& j, const ReportOptions& o) {
  doc->Section("summary", "Summary");
  doc->Paragraph("A: " + j.value("a", std::string()) + "; B: " + j.value("b", std::string()) + ".");
  doc->Table(kDifferenceHeader, {DifferenceRow("projection difference", j)});
  doc->Note(kMethodNote);
  doc->Section("difference-map", "Projection difference over the image");
  DifferenceMapFigure(doc, j, j.at("image_width").get<int>(), j.at("image_height").get<int>(),
                      "|project_B(R_b_a unproject_A(q)) - q| per grid cell, the fitted rotation compensated", o);
}

void CompareStereoReport(HtmlDocument* doc, const json& j, const ReportOptions& o) {
  const std::string unit = j.value("unit", std::string());
  doc->Section("summary", "Summary");
  doc->Paragraph("A: " + j.value("a", std::string()) + "; B: " + j.value("b", std::string()) + ".");
  doc->Table({"", "A", "B", "B - A"},
             {{"baseline (" + unit + ")", Fmt("%.4f", j.at("baseline_a").get<double>()),
               Fmt("%.4f", j.at("baseline_b").get<double>()), Fmt("%+.4f", j.at("baseline_difference").get<double>())},
              {"rotation between the rigs' R (deg)", "", "", Fmt("%.5f", j.at("rotation_difference_deg").get<double>())},
              {"angle between the T directions (deg)", "", "",
               Fmt("%.5f", j.at("translation_direction_difference_deg").get<double>())}});
  doc->Table(kDifferenceHeader, {DifferenceRow("left camera", j.at("left")), DifferenceRow("right camera", j.at("right"))});
  doc->Note(kMethodNote);
  doc->Note("The right cameras are compared in the left cameras' frames: the rotation of each rig is applied, the "
            "fitted rotation is what remains.");
  const json& rect = j.at("rectification");
  doc->Section("rectification", "Rectification difference");
  doc->Paragraph("A pixel's rectified position moves by " + Fmt("%.3f", rect.at("mean_px").get<double>()) +
                 " px on average (max " + Fmt("%.3f", rect.at("max_px").get<double>()) +
                 " px) from rig A's rectification to rig B's; vertically, which misaligns a stereo matcher's rows, by " +
                 Fmt("%.3f", rect.at("mean_abs_dy_px").get<double>()) + " px on average (max " +
                 Fmt("%.3f", rect.at("max_abs_dy_px").get<double>()) + " px).");
  const int w = j.at("image_width").get<int>(), h = j.at("image_height").get<int>();
  const auto& sides = rect.at("shifts_left_right");
  for (size_t s = 0; s < sides.size() && s < 2; ++s) {
    std::ostringstream d;
    d.precision(8);
    for (const auto& c : sides[s])
      if (c[2].is_number() && c[3].is_number())
        d << c[0].get<double>() << " " << c[1].get<double>() << " " << c[2].get<double>() << " " << c[3].get<double>()
          << " " << std::abs(c[3].get<double>()) << "\n";
    std::ostringstream g;
    g << ImageAxes(w, h) << "set palette defined (0 '#2c7bb6', 0.5 '#ffffbf', 1 '#d7191c')\nset cblabel '|dy| (px)'\n"
      << "plot 'shift.dat' using 1:2:3:4:5 with vectors head size 3,20 filled lc palette title "
      << "'rectified pixel, B minus A (true length)'\n";
    AddFigure(doc, g.str(), {{"shift.dat", d.str()}},
              std::string(s == 0 ? "Left" : "Right") + " image: how rig B's rectification moves each pixel "
              "relative to rig A's (colour: the vertical part)", o);
  }
  doc->Section("left-difference-map", "Left camera: projection difference");
  DifferenceMapFigure(doc, j.at("left"), w, h, "Left cameras, the fitted rotation compensated", o);
  doc->Section("right-difference-map", "Right camera: projection difference");
  DifferenceMapFigure(doc, j.at("right"), w, h, "Right cameras, in the left frames, the residual rotation compensated",
                      o);
}

}  // namespace report_internal
}  // namespace flexvi
