#include "flexvi/core/output_set.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <functional>
#include <random>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"

namespace fs = std::filesystem;

namespace flexvi {
namespace {

class OutputSetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("flexvi_output_set_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string P(const std::string& name) const { return (dir_ / name).string(); }
  // Every entry of the test folder, hidden temporaries included.
  std::vector<std::string> Entries() const {
    std::vector<std::string> out;
    for (const auto& e : fs::recursive_directory_iterator(dir_)) out.push_back(e.path().lexically_relative(dir_).string());
    std::sort(out.begin(), out.end());
    return out;
  }
  fs::path dir_;
};

TEST_F(OutputSetTest, NothingChangesBeforeCommitThenAllAtOnce) {
  WriteFileAtomically(P("a.yaml"), "old a");
  OutputSet out;
  out.AddFile(P("a.yaml"));
  out.AddFile(P("b.yaml"));
  out.AddFolder(P("images"));
  out.Write(P("a.yaml"), "new a");
  out.Write(P("b.yaml"), "new b");
  out.Write(P("images/x.png"), "x");
  out.Write(P("images/sub/y.png"), "y");
  EXPECT_EQ(ReadFile(P("a.yaml")), "old a");
  EXPECT_FALSE(fs::exists(P("b.yaml")));
  EXPECT_FALSE(fs::exists(P("images")));  // folders appear only at commit
  out.Commit();
  EXPECT_EQ(ReadFile(P("a.yaml")), "new a");
  EXPECT_EQ(ReadFile(P("b.yaml")), "new b");
  EXPECT_EQ(ReadFile(P("images/x.png")), "x");
  EXPECT_EQ(ReadFile(P("images/sub/y.png")), "y");
  EXPECT_EQ(Entries(), (std::vector<std::string>{"a.yaml", "b.yaml", "images", "images/sub", "images/sub/y.png",
                                                 "images/x.png"}));
}

TEST_F(OutputSetTest, WithoutCommitNothingIsLeft) {
  WriteFileAtomically(P("a.yaml"), "old a");
  fs::create_directories(P("existing"));
  WriteFileAtomically(P("existing/keep.png"), "keep");
  {
    OutputSet out;
    out.AddFile(P("a.yaml"));
    out.AddFolder(P("new_folder"));
    out.AddFolder(P("existing"));
    out.Write(P("a.yaml"), "new a");
    out.Write(P("new_folder/x.png"), "x");
    out.Write(P("existing/keep.png"), "replaced");
    // A failure here (an exception) unwinds through the destructor.
  }
  EXPECT_EQ(ReadFile(P("a.yaml")), "old a");
  EXPECT_EQ(ReadFile(P("existing/keep.png")), "keep");
  EXPECT_EQ(Entries(), (std::vector<std::string>{"a.yaml", "existing", "existing/keep.png"}));
}

TEST_F(OutputSetTest, ExistingFolderKeepsOtherFiles) {
  fs::create_directories(P("out"));
  WriteFileAtomically(P("out/other.txt"), "other");
  WriteFileAtomically(P("out/x.png"), "old");
  OutputSet out;
  out.AddFolder(P("out/"));
  out.Write(P("out/x.png"), "new");
  std::string staging = out.StagingFolder(P("out"));
  WriteFileAtomically(staging + "/from_program.png", "p");  // as gnuplot would
  out.Commit();
  EXPECT_EQ(ReadFile(P("out/x.png")), "new");
  EXPECT_EQ(ReadFile(P("out/other.txt")), "other");
  EXPECT_EQ(ReadFile(P("out/from_program.png")), "p");
  EXPECT_EQ(Entries(), (std::vector<std::string>{"out", "out/from_program.png", "out/other.txt", "out/x.png"}));
}

TEST_F(OutputSetTest, RefusesNodesThatAreNotRegularFiles) {
  WriteFileAtomically(P("real.yaml"), "real");
  fs::create_symlink(P("real.yaml"), P("link.yaml"));
  ASSERT_EQ(::mkfifo(P("fifo").c_str(), 0600), 0);
  fs::create_directories(P("folder"));
  OutputSet out;
  EXPECT_THROW(out.AddFile(P("link.yaml")), Error);
  EXPECT_THROW(out.AddFile(P("fifo")), Error);
  EXPECT_THROW(out.AddFile("/dev/null"), Error);
  EXPECT_THROW(out.AddFile(P("folder")), Error);
  EXPECT_THROW(out.AddFile(P("folder/")), Error);
  EXPECT_THROW(out.AddFile(P("missing/a.yaml")), Error);
  EXPECT_THROW(out.AddFolder(P("real.yaml")), Error);
  EXPECT_THROW(out.AddFolder(P("missing/out")), Error);
  EXPECT_THROW(WriteFileAtomically(P("link.yaml"), "x"), Error);
  EXPECT_TRUE(fs::is_symlink(P("link.yaml")));
  EXPECT_TRUE(fs::is_fifo(P("fifo")));
  EXPECT_EQ(ReadFile(P("real.yaml")), "real");
}

TEST_F(OutputSetTest, RefusesOneFileGivenAsTwoOutputsOrWrittenTwice) {
  OutputSet out;
  out.AddFile(P("a.yaml"));
  EXPECT_THROW(out.AddFile(P("./a.yaml")), Error);
  EXPECT_THROW(out.Write(P("undeclared.yaml"), "x"), Error);
  out.Write(P("a.yaml"), "one");
  EXPECT_THROW(out.Write(P("a.yaml"), "two"), Error);
  out.AddFolder(P("images"));
  out.Write(P("images/x.png"), "from a/x.png");
  EXPECT_THROW(out.Write(P("images/x.png"), "from b/x.png"), Error);
}

// Attack round 3 (issue 24), finding 3: an output that is one of the command's inputs (by
// path, through a link to its folder, by a hard link; a file of an output folder) is
// refused naming both, when declared or at Commit() for an input read after, and the
// input is kept.
TEST_F(OutputSetTest, RefusesAnOutputThatIsAnInput) {
  RecordInputs(true);
  struct Off {
    ~Off() { RecordInputs(false); }
  } off;
  WriteFileAtomically(P("cam.yaml"), "camera");
  WriteFileAtomically(P("img.png"), "image");
  WriteFileAtomically(P("late.json"), "poses");
  fs::create_hard_link(P("cam.yaml"), P("hard.yaml"));
  fs::create_directories(P("sub"));
  fs::create_symlink(dir_, P("sub/up"));
  EXPECT_EQ(ReadFile(P("cam.yaml")), "camera");
  EXPECT_EQ(ReadFile(P("img.png"), kImageFile).size(), 5u);
  const auto refused = [&](const std::function<void()>& f, const std::string& output,
                           const std::string& input) {
    try {
      f();
      ADD_FAILURE() << output << " was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()), "will not write '" + output +
                                           "': it is the input '" + input +
                                           "' (the same file), which the output would "
                                           "destroy: give the output another "
                                           "name");
    }
  };
  refused([&] { OutputSet().AddFile(P("cam.yaml")); }, P("cam.yaml"), P("cam.yaml"));
  refused([&] { OutputSet().AddFile(P("hard.yaml")); }, P("hard.yaml"), P("cam.yaml"));
  refused([&] { OutputSet().AddFile(P("sub/up/cam.yaml")); }, P("sub/up/cam.yaml"),
          P("cam.yaml"));
  refused(
      [&] {
        OutputSet out;
        out.AddFolder(dir_.string());
        out.Write(P("img.png"), "undistorted");
      },
      P("img.png"), P("img.png"));
  // Declared before the input is read: refused at Commit().
  refused(
      [&] {
        OutputSet out;
        out.AddFile(P("late.json"));
        ReadFile(P("late.json"));
        out.Write(P("late.json"), "result");
        out.Commit();
      },
      P("late.json"), P("late.json"));
  EXPECT_EQ(ReadFile(P("cam.yaml")), "camera");
  EXPECT_EQ(ReadFile(P("img.png")), "image");
  EXPECT_EQ(ReadFile(P("late.json")), "poses");
  // flexvi's own files are no inputs; a new name is written.
  OutputSet out;
  out.AddFile(P("new.yaml"));
  out.Write(P("new.yaml"), "x");
  EXPECT_NO_THROW(out.Commit());
}

// A page (HTML) is not judged as numbers whatever its name: its text may say "infinity".
TEST_F(OutputSetTest, APageNamedLikeJsonIsNotCheckedForNumbers) {
  OutputSet out;
  out.AddFile(P("page.json"));
  EXPECT_NO_THROW(out.Write(P("page.json"), "<!DOCTYPE html>\n<p>depth: infinity</p>\n"));
  OutputSet json;
  json.AddFile(P("data.json"));
  EXPECT_THROW(json.Write(P("data.json"), "{\"a\": inf}\n"), Error);
}

TEST_F(OutputSetTest, TargetTurnedIntoLinkBeforeCommitChangesNothing) {
  WriteFileAtomically(P("a.yaml"), "old a");
  WriteFileAtomically(P("z.yaml"), "old z");
  OutputSet out;
  out.AddFile(P("a.yaml"));
  out.AddFile(P("z.yaml"));
  out.Write(P("a.yaml"), "new a");
  out.Write(P("z.yaml"), "new z");
  fs::remove(P("z.yaml"));
  fs::create_symlink("/etc/passwd", P("z.yaml"));
  EXPECT_THROW(out.Commit(), Error);
  EXPECT_EQ(ReadFile(P("a.yaml")), "old a");  // checked before the first rename
  EXPECT_EQ(Entries(), (std::vector<std::string>{"a.yaml", "z.yaml"}));
}

// A child process writes one of two large contents over and over and is killed at a
// random moment: the file is always one of them, whole.
TEST_F(OutputSetTest, SigkillNeverLeavesATruncatedFile) {
  const std::string a(3 << 20, 'a'), b(2 << 20, 'b');
  const std::string path = P("big.bin");
  WriteFileAtomically(path, a);
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      for (int k = 0;; ++k) {
        OutputSet out;
        out.AddFile(path);
        out.Write(path, k % 2 ? a : b);
        out.Commit();
      }
    }
    ::usleep(std::uniform_int_distribution<int>(1000, 30000)(rng));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    const std::string now = ReadFile(path);
    EXPECT_TRUE(now == a || now == b) << "trial " << trial << ": " << now.size() << " bytes";
  }
}

// SIGINT (and SIGTERM) while outputs are staged: the temporaries go, the targets stay as
// they were, and the exit code is 128 + the signal.
TEST_F(OutputSetTest, InterruptRemovesStagedOutputsAndKeepsTargets) {
  for (const int sig : {SIGINT, SIGTERM}) {
    WriteFileAtomically(P("a.yaml"), "old a");
    int ready[2];
    ASSERT_EQ(::pipe(ready), 0);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      RemoveTemporariesOnInterrupt();
      OutputSet out;
      out.AddFile(P("a.yaml"));
      out.AddFolder(P("set"));
      out.Write(P("a.yaml"), "new a");
      out.Write(P("set/1.png"), "one");
      [[maybe_unused]] const ssize_t n = ::write(ready[1], "x", 1);
      for (;;) ::pause();
    }
    char c = 0;
    ASSERT_EQ(::read(ready[0], &c, 1), 1);
    ::close(ready[0]);
    ::close(ready[1]);
    EXPECT_GE(Entries().size(), 3u);  // the staged file and folder exist
    ::kill(pid, sig);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFEXITED(status)) << "signal " << sig;
    EXPECT_EQ(WEXITSTATUS(status), 128 + sig);
    EXPECT_EQ(ReadFile(P("a.yaml")), "old a");
    EXPECT_EQ(Entries(), std::vector<std::string>{"a.yaml"}) << "signal " << sig;
  }
}

// Temporaries a SIGKILLed run left behind are removed by the next run writing the same
// output; those of a process that still runs are left alone.
TEST_F(OutputSetTest, StaleTemporariesOfDeadProcessesAreRemoved) {
  const pid_t dead = ::fork();
  ASSERT_GE(dead, 0);
  if (dead == 0) ::_exit(0);
  int status = 0;
  ASSERT_EQ(::waitpid(dead, &status, 0), dead);  // reaped: the pid names no process now
  const std::string stale_file = ".a.yaml.flexvi-" + std::to_string(dead) + "-0";
  const std::string stale_folder = ".set.flexvi-" + std::to_string(dead) + "-3";
  const std::string live = ".a.yaml.flexvi-" + std::to_string(::getppid()) + "-1";
  WriteFileAtomically(P(stale_file), "partial");
  WriteFileAtomically(P(live), "a concurrent run's");
  fs::create_directories(P(stale_folder));
  WriteFileAtomically(P(stale_folder + "/1.png"), "x");
  OutputSet out;
  out.AddFile(P("a.yaml"));
  out.AddFolder(P("set"));
  EXPECT_FALSE(fs::exists(P(stale_file)));
  EXPECT_FALSE(fs::exists(P(stale_folder)));
  EXPECT_TRUE(fs::exists(P(live)));
}

// SIGTERM while a folder of outputs is being written, at moments spread over the writes:
// nothing is left. Before, the interrupt removed the staging folder while the writer
// created it again, or added a file to it during the removal (a synth of 500 views left
// its staging folder in 2 of 3 tries).
TEST_F(OutputSetTest, InterruptDuringWritesLeavesNothing) {
  for (int round = 0; round < 12; ++round) {
    int ready[2];
    ASSERT_EQ(::pipe(ready), 0);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      RemoveTemporariesOnInterrupt();
      OutputSet out;
      out.AddFolder(P("set"));
      out.AddFile(P("a.json"));
      out.Write(P("a.json"), "{}");
      [[maybe_unused]] const ssize_t n = ::write(ready[1], "x", 1);
      const std::string contents(20000, 'x');
      for (int i = 0;; ++i) out.Write(P("set/sub" + std::to_string(i % 7) + "/" + std::to_string(i) + ".png"), contents);
    }
    char c = 0;
    ASSERT_EQ(::read(ready[0], &c, 1), 1);
    ::close(ready[0]);
    ::close(ready[1]);
    ::usleep(1000 * round);
    ::kill(pid, SIGTERM);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 128 + SIGTERM);
    const std::vector<std::string> left = Entries();
    EXPECT_TRUE(left.empty()) << "round " << round << ": " << left.size() << " entries left, e.g. " << left.front();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
}

}  // namespace
}  // namespace flexvi
