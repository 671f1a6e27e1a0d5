#include "flexvi/core/process.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "flexvi/core/files.h"

namespace fs = std::filesystem;

namespace flexvi {
namespace {

class ProcessTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("flexvi_process_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(ProcessTest, ArgumentsReachTheProgramVerbatimWithoutAShell) {
  const std::string hostile = "x';touch PWNED;'\"$(touch PWNED2)\"`touch PWNED3`";
  const ProgramRun run = RunProgram({"printf", "%s", hostile}, dir_.string(), "out.txt");
  ASSERT_TRUE(run.Succeeded()) << run.error;
  EXPECT_EQ(ReadFile((dir_ / "out.txt").string()), hostile);
  for (const char* f : {"PWNED", "PWNED2", "PWNED3"}) {
    EXPECT_FALSE(fs::exists(dir_ / f));
    EXPECT_FALSE(fs::exists(f));
  }
}

TEST_F(ProcessTest, RunsInTheWorkingFolder) {
  const ProgramRun run = RunProgram({"pwd"}, dir_.string(), "pwd.txt");
  ASSERT_TRUE(run.Succeeded()) << run.error;
  EXPECT_EQ(ReadFile((dir_ / "pwd.txt").string()), fs::canonical(dir_).string() + "\n");
}

TEST_F(ProcessTest, ReportsExitCodesSignalsAndMissingPrograms) {
  const ProgramRun fails = RunProgram({"sh", "-c", "echo oops >&2; exit 3"}, dir_.string(), "", "err.txt");
  EXPECT_TRUE(fails.started);
  EXPECT_EQ(fails.exit_code, 3);
  EXPECT_EQ(ReadFile((dir_ / "err.txt").string()), "oops\n");
  const ProgramRun killed = RunProgram({"sh", "-c", "kill -9 $$"});
  EXPECT_TRUE(killed.started);
  EXPECT_EQ(killed.signal, 9);
  EXPECT_FALSE(killed.Succeeded());
  const ProgramRun missing = RunProgram({"flexvi-no-such-program-xyz"});
  EXPECT_FALSE(missing.started);
  EXPECT_FALSE(missing.error.empty());
}

}  // namespace
}  // namespace flexvi
