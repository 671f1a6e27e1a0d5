// Figures through gnuplot (a real plotting program, Debian's gnuplot-nox): each figure is
// written as a data file and a gnuplot script beside it, then rendered to PNG. Where
// gnuplot is missing the scripts stay, and the caller is told, so that nothing is lost.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace flexvi {

// Histogram of `values` with the normal density (mean, std) scaled over it.
struct HistogramFigure {
  std::string title;
  std::string x_label;
  std::vector<double> values;
  double mean = 0, std = 0;
  int bins = 24;
};

// One or more lines y(x) with points, sharing the axes.
struct LineFigure {
  std::string title, x_label, y_label;
  std::vector<double> x;
  std::vector<std::pair<std::string, std::vector<double>>> series;  // (label, y values)
  bool log_y = false;
};

// Writes `stem`.dat and `stem`.gp and, unless `render` is false, renders `stem`.png;
// returns false (and the reason) when gnuplot could not render it.
bool WriteHistogramFigure(const std::string& stem, const HistogramFigure& figure, std::string* error,
                          bool render = true);
bool WriteLineFigure(const std::string& stem, const LineFigure& figure, std::string* error, bool render = true);
// Renders figures written with render = false, in one gnuplot run (gnuplot's start-up
// costs more than a figure).
bool RenderFigures(const std::vector<std::string>& stems, std::string* error);

}  // namespace flexvi
