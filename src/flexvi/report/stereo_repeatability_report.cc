// The stereo repeatability experiment's report: the variance of F, T and R over the runs of
// the repeatable and the plain procedure.
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "flexvi/report/figures.h"
#include "flexvi/report/report_internal.h"

namespace flexvi {

namespace report_internal {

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
