#include "flexvi/report/figures.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "flexvi/core/error.h"
#include "flexvi/core/process.h"

namespace flexvi {

namespace {

void RequirePlainName(const std::string& name) {
  const bool plain = !name.empty() && name[0] != '.' &&
                     std::all_of(name.begin(), name.end(), [](char c) {
                       return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
                     });
  Require(plain, "internal: figure name '" + name + "' is not a plain file name");
}

bool Render(OutputSet* outputs, const std::string& folder, const std::vector<std::string>& names,
            std::string* error) {
  if (names.empty()) return true;
  std::vector<std::string> argv = {"gnuplot"};
  for (const auto& n : names) {
    RequirePlainName(n);
    argv.push_back(n + ".gp");
  }
  const std::string staging = outputs->StagingFolder(folder);
  const std::string log = names.front() + ".log";
  const ProgramRun run = RunProgram(argv, staging, "", log);
  if (run.Succeeded()) {
    std::remove((staging + "/" + log).c_str());
    return true;
  }
  if (!run.started) std::remove((staging + "/" + log).c_str());
  if (error)
    *error = !run.started ? "gnuplot is not installed (apt-get install gnuplot-nox)"
                          : "gnuplot failed, see " + folder + "/" + log;
  return false;
}

}  // namespace

std::string GnuplotString(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (c == '\'')
      out += "''";
    else if (u < 0x20 || u == 0x7f)
      out += '?';
    else
      out += c;
  }
  return out + "'";
}

bool RenderFigures(OutputSet* outputs, const std::string& folder, const std::vector<std::string>& names,
                   std::string* error) {
  return Render(outputs, folder, names, error);
}

bool WriteHistogramFigure(OutputSet* outputs, const std::string& folder, const std::string& name,
                          const HistogramFigure& f, std::string* error, bool render) {
  RequirePlainName(name);
  const auto [lo_it, hi_it] = std::minmax_element(f.values.begin(), f.values.end());
  double lo = f.values.empty() ? 0 : *lo_it, hi = f.values.empty() ? 1 : *hi_it;
  if (hi <= lo) hi = lo + 1e-12 + std::abs(lo) * 1e-9;
  const double width = (hi - lo) / f.bins;
  std::vector<int> counts(f.bins, 0);
  for (double v : f.values) counts[std::clamp(static_cast<int>((v - lo) / width), 0, f.bins - 1)]++;
  std::ostringstream data;
  data.precision(12);
  for (int b = 0; b < f.bins; ++b) data << lo + (b + 0.5) * width << " " << counts[b] << "\n";
  outputs->Write(folder + "/" + name + ".dat", data.str());
  std::ostringstream gp;
  gp.precision(12);
  gp << "set terminal pngcairo noenhanced size 800,560 font 'DejaVu Sans,11'\n"
     << "set output " << GnuplotString(name + ".png") << "\n"
     << "set title " << GnuplotString(f.title) << "\nset xlabel " << GnuplotString(f.x_label)
     << "\nset ylabel 'runs'\n"
     << "set style fill solid 0.5 border -1\nset boxwidth " << width << "\nset grid ytics\n"
     << "n = " << f.values.size() << "; w = " << width << "; m = " << f.mean << "; s = " << f.std << "\n"
     << "normal(x) = n * w / (s * sqrt(2 * pi)) * exp(-0.5 * ((x - m) / s) ** 2)\n"
     << "set samples 400\n"
     << "plot " << GnuplotString(name + ".dat") << " using 1:2 with boxes lc rgb '#4c72b0' title 'runs', "
     << "normal(x) with lines lw 2 lc rgb '#c44e52' title sprintf('normal fit: mean %.6g, std %.3g', m, s)\n";
  outputs->Write(folder + "/" + name + ".gp", gp.str());
  return !render || Render(outputs, folder, {name}, error);
}

bool WriteLineFigure(OutputSet* outputs, const std::string& folder, const std::string& name, const LineFigure& f,
                     std::string* error, bool render) {
  RequirePlainName(name);
  std::ostringstream data;
  data.precision(12);
  for (size_t i = 0; i < f.x.size(); ++i) {
    data << f.x[i];
    for (const auto& s : f.series) data << " " << s.second[i];
    data << "\n";
  }
  outputs->Write(folder + "/" + name + ".dat", data.str());
  std::ostringstream gp;
  gp << "set terminal pngcairo noenhanced size 800,560 font 'DejaVu Sans,11'\n"
     << "set output " << GnuplotString(name + ".png") << "\n"
     << "set title " << GnuplotString(f.title) << "\nset xlabel " << GnuplotString(f.x_label) << "\nset ylabel "
     << GnuplotString(f.y_label) << "\nset grid\nset key top right\n";
  if (f.log_y) gp << "set logscale y\n";
  gp << "plot ";
  for (size_t s = 0; s < f.series.size(); ++s)
    gp << (s ? ", " : "") << GnuplotString(name + ".dat") << " using 1:" << s + 2
       << " with linespoints lw 2 pt 7 title " << GnuplotString(f.series[s].first);
  gp << "\n";
  outputs->Write(folder + "/" + name + ".gp", gp.str());
  return !render || Render(outputs, folder, {name}, error);
}

}  // namespace flexvi
