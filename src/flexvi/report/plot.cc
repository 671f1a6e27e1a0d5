#include "flexvi/report/plot.h"

#include <stdlib.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/output_set.h"
#include "flexvi/core/process.h"
#include "flexvi/report/figures.h"
#include "flexvi/report/html.h"

namespace fs = std::filesystem;

namespace flexvi {

namespace {

std::atomic<int> figure_counter{0};

void ReplaceAll(std::string* s, const std::string& from, const std::string& to) {
  for (size_t pos = 0; (pos = s->find(from, pos)) != std::string::npos; pos += to.size()) s->replace(pos, from.size(), to);
}

// The <svg> element of gnuplot's output, its ids prefixed by `prefix`.
std::string InlineSvg(std::string svg, const std::string& prefix) {
  const size_t start = svg.find("<svg");
  if (start == std::string::npos) return "";
  svg.erase(0, start);
  for (const char q : {'\'', '"'}) {
    ReplaceAll(&svg, std::string("id=") + q, std::string("id=") + q + prefix);
    ReplaceAll(&svg, std::string("href=") + q + "#", std::string("href=") + q + "#" + prefix);
  }
  ReplaceAll(&svg, "url(#", "url(#" + prefix);
  return svg;
}

// Registered as a temporary, so that an interrupt during gnuplot removes it too (its data
// files reach hundreds of MB for a large result).
class TempFolder {
 public:
  TempFolder() {
    std::error_code ec;
    const fs::path tmp = fs::temp_directory_path(ec);
    if (ec) return;
    path_ = CreateTemporaryFolder((tmp / "flexvi-plot-XXXXXX").string());
  }
  ~TempFolder() {
    if (path_.empty()) return;
    std::error_code ec;
    fs::remove_all(path_, ec);
    UnregisterTemporary(path_);
  }
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

bool WritePlain(const std::string& path, const std::string& contents) {
  std::ofstream f(path, std::ios::binary);
  f << contents;
  return static_cast<bool>(f);
}

}  // namespace

void PlotOptions::Check() const {
  Require(!gnuplot.empty(), "the plotting program is not named");
  Require(width >= 100 && width <= 4000 && height >= 100 && height <= 4000, "figure size must be 100..4000 px");
}

PlotResult Plot(const std::string& commands, const std::map<std::string, std::string>& data,
                const std::string& caption, const PlotOptions& o) {
  o.Check();
  PlotResult out;
  const auto fail = [&](const std::string& why) {
    out.error = why;
    out.html = "<p class=\"note\">Figure not drawn (" + HtmlEscape(caption) + "): " + HtmlEscape(why) + "</p>\n";
    return out;
  };
  TempFolder dir;
  if (dir.path().empty()) return fail("no temporary folder for gnuplot");
  for (const auto& [name, contents] : data) {
    Require(!name.empty() && name.find('/') == std::string::npos && name[0] != '.',
            "internal: plot data name '" + name + "' is not a plain file name");
    if (!WritePlain(dir.path() + "/" + name, contents)) return fail("could not write gnuplot's data");
  }
  std::ostringstream gp;
  gp << "set terminal svg size " << o.width << "," << o.height << " dynamic noenhanced font 'DejaVu Sans,12'\n"
     << "set output 'figure.svg'\nset encoding utf8\n"
     << commands << "\n";
  if (!WritePlain(dir.path() + "/figure.gp", gp.str())) return fail("could not write gnuplot's script");
  const ProgramRun run = RunProgram({o.gnuplot, "figure.gp"}, dir.path(), "", "gnuplot.log");
  if (!run.started) return fail(o.gnuplot + " is not installed (apt-get install gnuplot-nox)");
  if (!run.Succeeded()) {
    std::string log;
    try {
      log = ReadOwnFile(dir.path() + "/gnuplot.log");
    } catch (const Error&) {
    }
    if (log.size() > 400) log = log.substr(log.size() - 400);
    return fail("gnuplot failed: " + log);
  }
  std::string svg;
  try {
    svg = ReadOwnFile(dir.path() + "/figure.svg");
  } catch (const Error&) {
    return fail("gnuplot wrote no figure");
  }
  const std::string prefix = "f" + std::to_string(++figure_counter) + "-";
  svg = InlineSvg(svg, prefix);
  if (svg.empty()) return fail("gnuplot's output is not SVG");
  out.drawn = true;
  out.html = "<figure>\n" + svg + "\n<figcaption>" + HtmlEscape(caption) + "</figcaption>\n</figure>\n";
  return out;
}

}  // namespace flexvi
