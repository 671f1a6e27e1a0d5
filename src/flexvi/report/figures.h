// Figures through gnuplot (a real plotting program, Debian's gnuplot-nox): each figure is
// written as a data file and a gnuplot script beside it, then rendered to PNG. Where
// gnuplot is missing the scripts stay, and the caller is told, so that nothing is lost.
// Figures are outputs of an OutputSet: they appear with the command's other outputs.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "flexvi/core/output_set.h"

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

// Stages `name`.dat and `name`.gp in the declared output folder `folder` of `outputs`
// and, unless `render` is false, renders `name`.png there; returns false (and the reason)
// when gnuplot could not render it. `name` is a plain file name ([A-Za-z0-9_.-]); the
// scripts name their files relatively, and gnuplot runs inside the (staging) folder,
// started without a shell. Every text reaches the script as a single-quoted gnuplot
// string (no backquote or macro expansion there), quotes doubled, control characters
// replaced by '?', so that no title, label or unit from an input file can add a command.
bool WriteHistogramFigure(OutputSet* outputs, const std::string& folder, const std::string& name,
                          const HistogramFigure& figure, std::string* error, bool render = true);
bool WriteLineFigure(OutputSet* outputs, const std::string& folder, const std::string& name,
                     const LineFigure& figure, std::string* error, bool render = true);
// Renders figures staged with render = false, in one gnuplot run (gnuplot's start-up
// costs more than a figure).
bool RenderFigures(OutputSet* outputs, const std::string& folder, const std::vector<std::string>& names,
                   std::string* error);

// `text` as a gnuplot single-quoted string literal (see above).
std::string GnuplotString(const std::string& text);

}  // namespace flexvi
