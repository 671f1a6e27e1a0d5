#include "flexvi/report/figures.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "flexvi/core/files.h"
#include "flexvi/core/process.h"

namespace fs = std::filesystem;

namespace flexvi {
namespace {

TEST(GnuplotString, QuotesAndControlCharactersCannotEndTheString) {
  EXPECT_EQ(GnuplotString("mm"), "'mm'");
  EXPECT_EQ(GnuplotString("it's"), "'it''s'");
  EXPECT_EQ(GnuplotString("a\nsystem('touch X')"), "'a?system(''touch X'')'");
  EXPECT_EQ(GnuplotString("`touch X` @m \"q\""), "'`touch X` @m \"q\"'");
}

// Titles and labels as a hostile pose file could make them; gnuplot runs them and no
// command is executed. Skips where gnuplot is not installed.
TEST(Figures, HostileTextsRenderAsTextOnly) {
  const fs::path dir = fs::temp_directory_path() / ("flexvi_figures_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string marker = (dir / "PWNED").string();
  const std::string unit = "mm'\nsystem('touch " + marker + "')\n#";
  LineFigure f{"title `touch " + marker + "` " + unit, "x (" + unit + ")", "y \"$(touch " + marker + ")\"",
               {1, 2, 3}, {{"a'\nsystem('touch " + marker + "')", {1, 4, 9}}}, false};
  HistogramFigure h;
  h.title = "hist " + unit;
  h.x_label = unit;
  h.values = {1, 2, 2, 3};
  h.mean = 2;
  h.std = 0.7;
  const std::string out_dir = (dir / "out").string();
  OutputSet outputs;
  outputs.AddFolder(out_dir);
  std::string error;
  const bool rendered = WriteLineFigure(&outputs, out_dir, "line", f, &error) &&
                        WriteHistogramFigure(&outputs, out_dir, "hist", h, &error);
  outputs.Commit();
  EXPECT_FALSE(fs::exists(marker));
  EXPECT_TRUE(fs::exists(out_dir + "/line.gp"));
  EXPECT_TRUE(fs::exists(out_dir + "/hist.dat"));
  if (!RunProgram({"gnuplot", "--version"}).started) {
    fs::remove_all(dir);
    GTEST_SKIP() << "gnuplot is not installed: the scripts were checked, not run";
  }
  EXPECT_TRUE(rendered) << error;
  EXPECT_GT(fs::file_size(out_dir + "/line.png"), 1000u);
  EXPECT_GT(fs::file_size(out_dir + "/hist.png"), 1000u);
  EXPECT_FALSE(fs::exists(marker));
  fs::remove_all(dir);
}

// The scripts left beside the figures name their files relatively: run by hand from
// inside the committed output folder (as a user redraws a figure after editing it), they
// draw it again there.
TEST(Figures, ScriptsRunFromInsideTheOutputFolder) {
  if (!RunProgram({"gnuplot", "--version"}).started) GTEST_SKIP() << "gnuplot is not installed";
  const fs::path dir = fs::temp_directory_path() / ("flexvi_figures_rerun_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string out_dir = (dir / "out").string();
  OutputSet outputs;
  outputs.AddFolder(out_dir);
  LineFigure f{"t", "x", "y", {1, 2, 3}, {{"a", {1, 4, 9}}}, false};
  std::string error;
  ASSERT_TRUE(WriteLineFigure(&outputs, out_dir, "line", f, &error)) << error;
  outputs.Commit();
  fs::remove(out_dir + "/line.png");
  const ProgramRun run = RunProgram({"gnuplot", "line.gp"}, out_dir);
  EXPECT_TRUE(run.Succeeded());
  EXPECT_GT(fs::file_size(out_dir + "/line.png"), 1000u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace flexvi
