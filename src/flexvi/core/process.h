// Starting other programs without a shell: argv is passed as it is, so that no file name
// or title can become a command.
#pragma once

#include <string>
#include <vector>

namespace flexvi {

struct ProgramRun {
  bool started = false;   // false: the program is not installed (or not executable)
  int exit_code = -1;     // its exit code when it exited normally, else -1
  int signal = 0;         // the signal that ended it, else 0
  std::string error;      // why it did not start
  bool Succeeded() const { return started && exit_code == 0; }
};

// Runs argv[0] (searched on PATH) with the arguments argv[1..] and waits for it. It runs
// in `working_dir` (empty: ours), reads /dev/null, and writes its stdout and stderr into
// the files `stdout_path` and `stderr_path` (relative to `working_dir`; empty: /dev/null).
ProgramRun RunProgram(const std::vector<std::string>& argv, const std::string& working_dir = "",
                      const std::string& stdout_path = "", const std::string& stderr_path = "");

}  // namespace flexvi
