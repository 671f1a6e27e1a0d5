// The hand-eye outlier experiment's report: the methods compared, the cross-validation over
// the poses, and Var_sum against the threshold.
#include <sstream>
#include <string>
#include <vector>

#include "flexvi/report/figures.h"
#include "flexvi/report/report_internal.h"

namespace flexvi {

namespace report_internal {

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

}  // namespace report_internal
}  // namespace flexvi
