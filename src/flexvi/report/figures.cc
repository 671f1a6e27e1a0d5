#include "flexvi/report/figures.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "flexvi/core/files.h"

namespace flexvi {

namespace {

bool Render(const std::vector<std::string>& stems, std::string* error) {
  if (stems.empty()) return true;
  std::string command = "gnuplot";
  for (const auto& s : stems) command += " '" + s + ".gp'";
  const std::string log = stems.front() + ".log";
  command += " 2>'" + log + "'";
  const int rc = std::system(command.c_str());
  if (rc == 0) {
    std::remove(log.c_str());
    return true;
  }
  if (error)
    *error = (rc == 127 * 256 || rc == 127) ? "gnuplot is not installed (apt-get install gnuplot-nox)"
                                            : "gnuplot failed, see " + log;
  return false;
}

std::string Quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) out += (c == '"' ? '\'' : c);
  return out + "\"";
}

}  // namespace

bool RenderFigures(const std::vector<std::string>& stems, std::string* error) { return Render(stems, error); }

bool WriteHistogramFigure(const std::string& stem, const HistogramFigure& f, std::string* error, bool render) {
  const auto [lo_it, hi_it] = std::minmax_element(f.values.begin(), f.values.end());
  double lo = f.values.empty() ? 0 : *lo_it, hi = f.values.empty() ? 1 : *hi_it;
  if (hi <= lo) hi = lo + 1e-12 + std::abs(lo) * 1e-9;
  const double width = (hi - lo) / f.bins;
  std::vector<int> counts(f.bins, 0);
  for (double v : f.values) counts[std::min(f.bins - 1, static_cast<int>((v - lo) / width))]++;
  std::ostringstream data;
  data.precision(12);
  for (int b = 0; b < f.bins; ++b) data << lo + (b + 0.5) * width << " " << counts[b] << "\n";
  WriteFileAtomically(stem + ".dat", data.str());
  std::ostringstream gp;
  gp.precision(12);
  gp << "set terminal pngcairo noenhanced size 800,560 font 'DejaVu Sans,11'\n"
     << "set output " << Quoted(stem + ".png") << "\n"
     << "set title " << Quoted(f.title) << "\nset xlabel " << Quoted(f.x_label) << "\nset ylabel 'runs'\n"
     << "set style fill solid 0.5 border -1\nset boxwidth " << width << "\nset grid ytics\n"
     << "n = " << f.values.size() << "; w = " << width << "; m = " << f.mean << "; s = " << f.std << "\n"
     << "normal(x) = n * w / (s * sqrt(2 * pi)) * exp(-0.5 * ((x - m) / s) ** 2)\n"
     << "set samples 400\n"
     << "plot " << Quoted(stem + ".dat") << " using 1:2 with boxes lc rgb '#4c72b0' title 'runs', "
     << "normal(x) with lines lw 2 lc rgb '#c44e52' title sprintf('normal fit: mean %.6g, std %.3g', m, s)\n";
  WriteFileAtomically(stem + ".gp", gp.str());
  return !render || Render({stem}, error);
}

bool WriteLineFigure(const std::string& stem, const LineFigure& f, std::string* error, bool render) {
  std::ostringstream data;
  data.precision(12);
  for (size_t i = 0; i < f.x.size(); ++i) {
    data << f.x[i];
    for (const auto& s : f.series) data << " " << s.second[i];
    data << "\n";
  }
  WriteFileAtomically(stem + ".dat", data.str());
  std::ostringstream gp;
  gp << "set terminal pngcairo noenhanced size 800,560 font 'DejaVu Sans,11'\n"
     << "set output " << Quoted(stem + ".png") << "\n"
     << "set title " << Quoted(f.title) << "\nset xlabel " << Quoted(f.x_label) << "\nset ylabel "
     << Quoted(f.y_label) << "\nset grid\nset key top right\n";
  if (f.log_y) gp << "set logscale y\n";
  gp << "plot ";
  for (size_t s = 0; s < f.series.size(); ++s)
    gp << (s ? ", " : "") << Quoted(stem + ".dat") << " using 1:" << s + 2 << " with linespoints lw 2 pt 7 title "
       << Quoted(f.series[s].first);
  gp << "\n";
  WriteFileAtomically(stem + ".gp", gp.str());
  return !render || Render({stem}, error);
}

}  // namespace flexvi
