// Figures for the HTML reports, drawn by gnuplot (Debian's gnuplot-nox) with its svg
// terminal and inlined into the page. gnuplot is started without a shell (RunProgram) in
// a private temporary folder holding the script and its data files, which the script
// names relatively; every text reaches the script through GnuplotString (figures.h).
// Where gnuplot is missing or fails, the figure is replaced by a note saying so: a report
// is never lost for want of a figure.
#pragma once

#include <map>
#include <string>

namespace flexvi {

struct PlotOptions {
  std::string gnuplot = "gnuplot";  // the program (searched on PATH)
  int width = 900, height = 560;    // the SVG's size in CSS pixels
  void Check() const;
};

struct PlotResult {
  bool drawn = false;
  std::string html;   // <figure> with the inline SVG, or a note why there is none
  std::string error;  // why not drawn
};

// Runs `commands` (gnuplot commands after the terminal and output are set; they may read
// the files of `data`, keyed by plain file names) and returns the figure, captioned by
// `caption` (escaped). SVG element ids are prefixed per figure so that figures in one
// page cannot clash.
PlotResult Plot(const std::string& commands, const std::map<std::string, std::string>& data,
                const std::string& caption, const PlotOptions& options);

}  // namespace flexvi
