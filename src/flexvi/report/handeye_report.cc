// The hand-eye report: the result, the per-movement AX = XB misfit, the fixed frame's spread
// over the poses and the movements' rotation coverage.
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "flexvi/core/error.h"
#include "flexvi/report/figures.h"
#include "flexvi/report/report_internal.h"

namespace flexvi {

using report_internal::json;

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

namespace report_internal {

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

}  // namespace report_internal
}  // namespace flexvi
