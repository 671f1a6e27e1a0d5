// The hand-eye, experiment and comparison reports.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "flexvi/core/error.h"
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

void AddHandEyeReportData(const std::vector<Rigid3>& T_base_flange, json* j) {
  (*j)["report_kind"] = "handeye";
  json axes = json::array();
  for (const auto& m : j->value("movements", json::array())) {
    const size_t a = m.at("i").get<size_t>(), b = m.at("j").get<size_t>();
    Require(a < T_base_flange.size() && b < T_base_flange.size(), "internal: a movement names a pose not given");
    const Eigen::Vector3d r = (T_base_flange[a].Inverse() * T_base_flange[b]).AxisAngle() * 180 / M_PI;
    axes.push_back({r.x(), r.y(), r.z()});
  }
  (*j)["movement_axes"] = axes;
}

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

void HandEyeReport(HtmlDocument* doc, const json& j, const ReportOptions& o) {
  const std::string unit = j.value("unit", std::string());
  doc->Section("summary", "Summary");
  std::string x_name;
  for (const char* n : {"T_flange_camera", "T_base_camera"})
    if (j.contains(n)) x_name = n;
  doc->Paragraph("Method " + j.value("method", std::string("?")) + ", " + j.value("setup", std::string("?")) +
                 ", movement pairs: " + j.value("pairs", std::string("?")) + ". Var_sum (the spread of " +
                 j.value("precision_of", std::string("the fixed frame")) + " over the poses) " +
                 NumberCell(j, "translation_variance_sum", "%.5g") + " " + unit + "^2; rotation spread " +
                 NumberCell(j, "rotation_spread_deg", "%.4f") + " deg.");
  for (const auto& w : j.value("warnings", json::array())) doc->Warning(w.get<std::string>());
  for (const auto& n : j.value("notes", json::array())) doc->Note(n.get<std::string>());
  doc->Section("result", "The result");
  std::vector<std::vector<std::string>> rows;
  if (!x_name.empty()) {
    const Eigen::MatrixXd x = MatrixFromJson(j[x_name]);
    for (int r = 0; r < x.rows(); ++r) {
      std::vector<std::string> row = {r == 0 ? x_name : ""};
      for (int c = 0; c < x.cols(); ++c) row.push_back(Fmt("%.6f", x(r, c)));
      rows.push_back(row);
    }
    doc->Table({"", "", "", "", ""}, rows);
  }
  const auto tv = j.value("translation_variance", std::vector<double>{});
  if (tv.size() == 3)
    doc->Table({"Var_sum component", "x", "y", "z", "sum"},
               {{"variance (" + unit + "^2)", Fmt("%.5g", tv[0]), Fmt("%.5g", tv[1]), Fmt("%.5g", tv[2]),
                 Fmt("%.5g", tv[0] + tv[1] + tv[2])}});
  if (j.contains("std_dev") && j["std_dev"].is_object()) {
    std::vector<std::vector<std::string>> sd;
    for (const auto& [k, v] : j["std_dev"].items())
      sd.push_back({k, Cell(v)});
    doc->Paragraph("Std devs (" + TextOr(j, "std_dev_method", "not computed") + "):");
    doc->Table({"", "value"}, sd);
  }
  doc->Section("movements", "Per-movement AX vs XB misfit");
  std::ostringstream d;
  d.precision(8);
  std::vector<std::vector<std::string>> mrows;
  const json movements = j.value("movements", json::array());
  int k = 0;
  for (const auto& m : movements)
    d << k++ << " " << m.at("translation").get<double>() << " " << m.at("rotation_deg").get<double>() << "\n";
  // The table worst first: by the translation misfit, then the rotation's.
  std::vector<size_t> order(movements.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    const double ta = movements[a].at("translation").get<double>(), tb = movements[b].at("translation").get<double>();
    return ta != tb ? ta > tb : movements[a].at("rotation_deg").get<double>() > movements[b].at("rotation_deg").get<double>();
  });
  for (size_t i : order) {
    const json& m = movements[i];
    mrows.push_back({std::to_string(i), NumberCell(m, "i", "%.0f") + " -> " + NumberCell(m, "j", "%.0f"),
                     Fmt("%.4f", m.at("translation").get<double>()), Fmt("%.4f", m.at("rotation_deg").get<double>())});
  }
  std::ostringstream g;
  g << "set grid\nset xlabel 'movement'\nset ylabel " << GnuplotString("translation misfit (" + unit + ")")
    << "\nset y2label 'rotation misfit (deg)'\nset y2tics\nset ytics nomirror\nset key top left\n"
    << "plot 'mov.dat' using 1:2 with impulses lw 2 lc rgb '#4c72b0' title 'translation', "
       "'' using 1:3 axes x1y2 with points pt 7 lc rgb '#c44e52' title 'rotation'\n";
  if (k) AddFigure(doc, g.str(), {{"mov.dat", d.str()}}, "How far each movement pair is from AX = XB", o, 0, 480);
  std::vector<bool> none;
  if (!mrows.empty()) doc->Paragraph("The movements, the worst translation misfit first (the figure keeps their order):");
  if (mrows.size() <= 400)
    doc->Table({"movement (worst first)", "poses", "translation misfit (" + unit + ")", "rotation misfit (deg)"}, mrows);
  doc->Section("poses", "Spread of the fixed frame over the poses");
  const std::string key = "per_pose_" + j.value("precision_of", std::string("T_base_target"));
  if (j.contains(key)) {
    std::ostringstream p;
    p.precision(9);
    std::vector<double> sx, sy, sz;
    for (const auto& q : j[key]) {
      const auto t = q.at("translation").get<std::vector<double>>();
      sx.push_back(t.at(0)), sy.push_back(t.at(1)), sz.push_back(t.at(2));
    }
    const auto mean = [](const std::vector<double>& v) {
      double s = 0;
      for (double x : v) s += x;
      return v.empty() ? 0 : s / v.size();
    };
    const double mx = mean(sx), my = mean(sy), mz = mean(sz);
    for (size_t i = 0; i < sx.size(); ++i) p << i << " " << sx[i] - mx << " " << sy[i] - my << " " << sz[i] - mz << "\n";
    std::ostringstream g2;
    g2 << "set grid\nset xlabel 'pose'\nset ylabel " << GnuplotString("offset from the mean (" + unit + ")")
       << "\nset key top left\nplot 'pose.dat' using 1:2 with linespoints pt 7 title 'x', '' using 1:3 with "
          "linespoints pt 7 title 'y', '' using 1:4 with linespoints pt 7 title 'z'\n";
    AddFigure(doc, g2.str(), {{"pose.dat", p.str()}},
              j.value("precision_of", std::string()) + " of each pose, from its mean (the Var_sum components)", o, 0,
              480);
  } else {
    doc->Note("The result holds no per-pose frames.");
  }
  if (j.contains("movement_axes")) {
    doc->Section("rotation-coverage", "Rotation coverage of the movements");
    std::ostringstream a;
    double m = 1;
    for (const auto& mv : j["movement_axes"]) {
      const auto v = mv.get<std::vector<double>>();
      a << v.at(0) << " " << v.at(1) << " " << v.at(2) << "\n";
      for (int c = 0; c < 3; ++c) m = std::max(m, 1.1 * std::abs(v.at(c)));
    }
    std::ostringstream g3;
    g3 << "set view equal xyz\nset view 60, 30\nset xrange [" << -m << ":" << m << "]\nset yrange [" << -m << ":"
       << m << "]\nset zrange [" << -m << ":" << m << "]\n"
       << "set xlabel 'x'\nset ylabel 'y'\nset zlabel 'z'\n"
       << "set xyplane at " << -m << "\nset grid x y z\n"
       // Each movement a point (its rotation vector's tip), its shadow on the floor for depth.
       << "splot 'axes.dat' using 1:2:(" << -m << ") with points pt 7 ps 0.6 lc rgb '#c8c8c8' notitle, "
       << "'axes.dat' using 1:2:3 with points pt 7 ps 1.1 lc rgb '#4c72b0' title 'rotation vector of a movement (deg)', "
       << "'-' using 1:2:3 with points pt 1 ps 2 lw 2 lc rgb '#333333' title 'no rotation'\n0 0 0\ne\n";
    AddFigure(doc, g3.str(), {{"axes.dat", a.str()}},
              "Each movement's rotation vector (axis times angle, degrees, in the flange/gripper frame) as a point, "
              "its shadow grey on the floor: points spread in direction determine the hand-eye rotation; points "
              "along one line through the origin (parallel axes) do not",
              o);
  }
}

void TrueIntrinsicsReport(HtmlDocument* doc, const json& j, const ReportOptions& o) {
  doc->Section("summary", "Summary");
  for (const auto& w : j.value("warnings", json::array())) doc->Warning(w.get<std::string>());
  doc->Paragraph(NumberCell(j, "runs_kept", "%.0f") + " of " + NumberCell(j, "runs", "%.0f") +
                 " subset calibrations of " + NumberCell(j, "subset_size", "%.0f") + " images (of " +
                 NumberCell(j, "views", "%.0f") + ") kept; model " + j.value("model", std::string()) + ".");
  const json& params = j.at("parameters");
  const json all = j.value("all_images", json::object());
  std::vector<std::vector<std::string>> rows;
  for (const auto& [name, p] : params.items()) {
    rows.push_back({name, NumberCell(p, "mean", "%.6f"), NumberCell(p, "std", "%.6f"),
                    p.contains("std_dev_of_mean") ? NumberCell(p, "std_dev_of_mean", "%.6f") : "",
                    all.contains(name) && all[name].is_object() ? NumberCell(all[name], "value", "%.6f")
                    : all.contains(name) && all[name].is_number() ? Fmt("%.6f", all[name].get<double>()) : "",
                    all.contains(name) && all[name].is_object() ? Cell(all[name].value("std_dev", json())) : ""});
  }
  doc->Table({"", "true (mean of subsets)", "subset std", "mean's std", "all images", "its std dev"}, rows);
  doc->Section("histograms", "Histograms of the subset calibrations");
  if (!j.contains("run_values")) {
    doc->Note("The summary holds no per-run values (written by an older flexvi).");
    return;
  }
  for (const auto& [name, values] : j["run_values"].items()) {
    const auto v = values.get<std::vector<double>>();
    if (v.size() < 2) continue;
    const auto [lo_it, hi_it] = std::minmax_element(v.begin(), v.end());
    double lo = *lo_it, hi = *hi_it;
    if (hi <= lo) hi = lo + 1e-9 * std::max(1.0, std::abs(lo));
    const int bins = 24;
    const double width = (hi - lo) / bins;
    std::vector<int> counts(bins, 0);
    for (double x : v) counts[std::clamp(static_cast<int>((x - lo) / width), 0, bins - 1)]++;
    std::ostringstream d;
    d.precision(12);
    for (int b = 0; b < bins; ++b) d << lo + (b + 0.5) * width << " " << counts[b] << "\n";
    // The fitted normal needs the subsets' mean and std (a summary without them is refused).
    const double mean = params.at(name).at("mean").get<double>();
    const double sd = params.at(name).at("std").get<double>();
    std::ostringstream g;
    g.precision(12);
    g << "set style fill solid 0.5 border -1\nset boxwidth " << width << "\nset grid ytics\nset ylabel 'runs'\n"
      << "set xlabel " << GnuplotString(name) << "\nset key top right\nset samples 400\n"
      << "n = " << v.size() << "; w = " << width << "; m = " << mean << "; s = " << std::max(sd, 1e-300) << "\n"
      << "normal(x) = n * w / (s * sqrt(2 * pi)) * exp(-0.5 * ((x - m) / s) ** 2)\n";
    std::string extra;
    if (all.contains(name) && all[name].is_object() && all[name].contains("value")) {
      g << "set arrow from " << all[name]["value"].get<double>() << ", graph 0 to "
        << all[name]["value"].get<double>() << ", graph 1 nohead lw 2 dt 2 lc rgb '#222222'\n";
      extra = "; dashed: the all-images value";
    } else if (name == "rms" && all.contains("rms") && all["rms"].is_number()) {
      g << "set arrow from " << all["rms"].get<double>() << ", graph 0 to " << all["rms"].get<double>()
        << ", graph 1 nohead lw 2 dt 2 lc rgb '#222222'\n";
      extra = "; dashed: the all-images value";
    }
    g << "plot 'h.dat' using 1:2 with boxes lc rgb '#4c72b0' title 'runs', normal(x) with lines lw 2 lc rgb "
         "'#c44e52' title 'normal fit'\n";
    AddFigure(doc, g.str(), {{"h.dat", d.str()}},
              name + ": " + std::to_string(v.size()) + " kept runs, normal fit (mean " + Fmt("%.6g", mean) +
                  ", std " + Fmt("%.3g", sd) + ")" + extra,
              o, 700, 420);
  }
  if (j.contains("spread_vs_size")) {
    std::ostringstream d;
    for (const auto& r : j["spread_vs_size"])
      d << r.at("size").get<int>() << " " << DataNumber(r, "fx_std") << " " << DataNumber(r, "fy_std") << " "
        << DataNumber(r, "cx_std") << " " << DataNumber(r, "cy_std") << "\n";
    doc->Section("spread-vs-size", "Spread against the subset size");
    AddFigure(doc,
              "set grid\nset logscale y\nset xlabel 'images per subset'\nset ylabel 'std dev (px)'\nplot 's.dat' "
              "using 1:2 with linespoints lw 2 pt 7 title 'fx', '' using 1:3 with linespoints lw 2 pt 7 title 'fy', "
              "'' using 1:4 with linespoints lw 2 pt 7 title 'cx', '' using 1:5 with linespoints lw 2 pt 7 title 'cy'\n",
              {{"s.dat", d.str()}}, "Spread of the subset calibrations against the subset size", o);
  }
}

void HandEyeOutliersReport(HtmlDocument* doc, const json& j, const ReportOptions& o) {
  const std::string unit = j.value("unit", std::string());
  doc->Section("summary", "Summary");
  for (const auto& w : j.value("warnings", json::array())) doc->Warning(w.get<std::string>());
  doc->Paragraph("Var_sum over all poses " + NumberCell(j, "var_sum_before", "%.5g") + " -> " +
                 NumberCell(j, "var_sum_after", "%.5g") + " " + unit + "^2 at the threshold " +
                 NumberCell(j, "optimal_threshold", "%.5g") + " " + unit + " (" +
                 NumberCell(j, "movements_kept", "%.0f") + " movements kept). " +
                 j.value("var_sum_definition", std::string()) + ".");
  std::vector<std::vector<std::string>> rows;
  for (const auto& c : j.value("comparison", json::array())) {
    std::string other;
    for (const auto& v : c.value("var_sum_out_of_sample", json::array())) other += (other.empty() ? "" : ", ") + Fmt("%.5g", v.get<double>());
    rows.push_back({c.value("method", std::string()), NumberCell(c, "movements_kept", "%.0f"),
                    NumberCell(c, "var_sum_all_poses", "%.5g"), other});
  }
  doc->Table({"method", "movements kept", "Var_sum, all poses (" + unit + "^2)", "out of sample"}, rows);
  for (const auto& n : j.value("notes", json::array())) doc->Note(n.get<std::string>());
  // The out-of-sample evidence that the threshold helps: poses held out of each fold's solve.
  if (j.contains("cross_validation")) {
    const json& cv = j["cross_validation"];
    doc->Section("cross-validation", "Cross-validation over the poses");
    doc->Paragraph(NumberCell(cv, "folds", "%.0f") + "-fold cross-validation, " +
                   NumberCell(cv, "held_out_poses", "%.0f") + " held-out poses; score: " +
                   cv.value("score", std::string("not in the result")) +
                   ". Lower is better: the method whose X places poses it did not see closest to the others.");
    std::vector<std::vector<std::string>> cv_rows;
    for (const auto& m : cv.value("methods", json::array()))
      cv_rows.push_back({m.value("method", std::string()), NumberCell(m, "mean_squared_distance", "%.5g"),
                         NumberCell(m, "median_squared_distance", "%.5g")});
    doc->Table({"method", "mean squared distance (" + unit + "^2)", "median squared distance (" + unit + "^2)"},
               cv_rows);
    for (const auto& n : cv.value("notes", json::array())) doc->Note(n.get<std::string>());
  }
  doc->Section("sweep", "Var_sum against the threshold");
  if (!j.contains("sweep")) {
    doc->Note("The summary holds no sweep (written by an older flexvi).");
    return;
  }
  std::ostringstream d;
  d.precision(10);
  for (const auto& r : j["sweep"])
    d << r.at("threshold").get<double>() << " " << r.at("var_sum").get<double>() << " " << r.at("variance")[0].get<double>()
      << " " << r.at("variance")[1].get<double>() << " " << r.at("variance")[2].get<double>() << " "
      << DataNumber(r, "movements_kept") << "\n";
  // The chosen threshold and the all-movements line are drawn only when the summary has them.
  const bool have_t = j.contains("optimal_threshold") && j["optimal_threshold"].is_number();
  const double t = have_t ? j["optimal_threshold"].get<double>() : 0.0;
  std::ostringstream g;
  g << "set grid\nset xlabel " << GnuplotString("threshold dist_i (" + unit + ")") << "\nset ylabel "
    << GnuplotString("Var_sum (" + unit + "^2)") << "\nset y2label 'movements kept'\nset y2tics\nset ytics nomirror\n"
    << "set key top right\n";
  if (have_t)
    g << "set arrow from " << t << ", graph 0 to " << t << ", graph 1 nohead lw 2 dt 2 lc rgb '#c44e52'\n"
      << "set label 1 " << GnuplotString(Fmt("chosen %.4g", t)) << " at " << t << ", graph 0.95 left offset 0.5,0\n";
  g << "plot 'sweep.dat' using 1:2 with linespoints lw 2 pt 7 lc rgb '#4c72b0' title 'Var_sum', ";
  if (j.contains("var_sum_before") && j["var_sum_before"].is_number())
    g << j["var_sum_before"].get<double>() << " with lines dt 2 lc rgb '#333333' title 'all movements', ";
  g << "'' using 1:6 axes x1y2 with steps lc rgb '#55a868' title 'movements kept'\n";
  AddFigure(doc, g.str(), {{"sweep.dat", d.str()}},
            "Var_sum of T_base_target over every pose against the movement threshold; the chosen threshold "
            "dashed, the movements kept on the right axis",
            o);
  AddFigure(doc,
            "set grid\nset xlabel " + GnuplotString("threshold (" + unit + ")") + "\nset ylabel " +
                GnuplotString("variance (" + unit + "^2)") + "\n" +
                (have_t ? "set arrow from " + Fmt("%.12g", t) + ", graph 0 to " + Fmt("%.12g", t) +
                              ", graph 1 nohead lw 2 dt 2 lc rgb '#c44e52'\n"
                        : std::string()) +
                "plot 'sweep.dat' using 1:3 with "
                "linespoints pt 7 title 'x', '' using 1:4 with linespoints pt 7 title 'y', '' using 1:5 with "
                "linespoints pt 7 title 'z'\n",
            {{"sweep.dat", d.str()}}, "The components of Var_sum (per axis)", o, 0, 460);
}

void StereoRepeatabilityReport(HtmlDocument* doc, const json& j, const ReportOptions& o) {
  const std::string unit = j.value("unit", std::string());
  doc->Section("summary", "Summary");
  for (const auto& w : j.value("warnings", json::array())) doc->Warning(w.get<std::string>());
  doc->Paragraph(NumberCell(j, "runs", "%.0f") + " runs of each kind; repeatable: the best of " +
                 NumberCell(j, "subsets", "%.0f") + " subsets of " + NumberCell(j, "subset_size", "%.0f") +
                 " pairs (of " + NumberCell(j, "pairs_available", "%.0f") + ").");
  doc->Section("f-variance", "Variance of F, relative to each element's size");
  const auto vr = j.at("F_variance").at("repeatable").get<std::vector<double>>();
  const auto vp = j.at("F_variance").at("plain").get<std::vector<double>>();
  const bool have_mean = j.contains("F_mean");
  std::vector<double> mr(9, NAN), mp(9, NAN);
  if (have_mean) {
    mr = j["F_mean"].at("repeatable").get<std::vector<double>>();
    mp = j["F_mean"].at("plain").get<std::vector<double>>();
  }
  std::ostringstream d;
  d.precision(10);
  std::vector<std::vector<std::string>> rows;
  for (int i = 0; i < 8 && i < static_cast<int>(vr.size()); ++i) {
    const std::string name = "F" + std::to_string(i / 3 + 1) + std::to_string(i % 3 + 1);
    const double rr = have_mean ? std::sqrt(vr[i]) / std::abs(mr.at(i)) : NAN;
    const double rp = have_mean ? std::sqrt(vp[i]) / std::abs(mp.at(i)) : NAN;
    d << i << " " << DataLabel(name) << " " << (std::isfinite(rr) ? rr : NAN) << " " << (std::isfinite(rp) ? rp : NAN)
      << "\n";
    // Ratios of a zero or negative variance or mean are not defined: "-", never inf or nan.
    rows.push_back({name, have_mean ? Fmt("%.4e", mp.at(i)) : "", Fmt("%.4e", vr[i]), Fmt("%.4e", vp[i]),
                    FiniteOr("%.4g", rr), FiniteOr("%.4g", rp), FiniteOr("%.3f", vp[i] > 0 ? vr[i] / vp[i] : NAN)});
  }
  if (have_mean)
    AddFigure(doc,
              "set style data histograms\nset style histogram clustered gap 1\nset style fill solid 0.8 border -1\n"
              "set grid ytics\nset logscale y\nset ylabel 'std dev / |mean|'\nset key top left\n"
              "plot 'f.dat' using 3:xtic(2) title 'repeatable' lc rgb '#4c72b0', '' using 4 title 'plain' lc rgb "
              "'#c44e52'\n",
              {{"f.dat", d.str()}}, "Relative spread of each element of F (F33 = 1): std dev over the runs divided by "
              "the element's mean magnitude", o, 0, 460);
  else
    doc->Note("The summary holds no means of F (written by an older flexvi): only raw variances below.");
  doc->Table({"element", "mean (plain)", "variance, repeatable", "variance, plain", "relative std, repeatable",
              "relative std, plain", "variance ratio"},
             rows);
  doc->Section("t-variance", "Variance of T and R");
  const auto tr = j.at("T_variance").at("repeatable").get<std::vector<double>>();
  const auto tp = j.at("T_variance").at("plain").get<std::vector<double>>();
  std::vector<std::vector<std::string>> trows;
  for (int i = 0; i < 3; ++i)
    trows.push_back({"T" + std::to_string(i + 1) + " (" + unit + "^2)", Fmt("%.4e", tr.at(i)), Fmt("%.4e", tp.at(i))});
  const auto rr = j.at("R_variance").at("repeatable").get<std::vector<double>>();
  const auto rp = j.at("R_variance").at("plain").get<std::vector<double>>();
  for (int i = 0; i < 9 && i < static_cast<int>(rr.size()); ++i)
    trows.push_back({"R" + std::to_string(i / 3 + 1) + std::to_string(i % 3 + 1), Fmt("%.4e", rr[i]), Fmt("%.4e", rp.at(i))});
  doc->Table({"", "repeatable", "plain"}, trows);
}

}  // namespace report_internal
}  // namespace flexvi
