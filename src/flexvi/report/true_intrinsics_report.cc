// The true-intrinsics experiment's report: the subsets' means and spreads, their histograms
// with the fitted normal, and the spread against the subset size.
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "flexvi/report/figures.h"
#include "flexvi/report/report_internal.h"

namespace flexvi {

namespace report_internal {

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

}  // namespace report_internal
}  // namespace flexvi
