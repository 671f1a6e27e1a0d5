// All outputs of a command, written together at the end or not at all.
//
// A command declares every output up front (AddFile, AddFolder), which checks each one
// before any work: its folder exists and is writable, and the target is absent or a
// regular file (a folder for AddFolder). Symbolic links, FIFOs, sockets and device
// nodes are refused, never replaced. Contents are then staged in temporaries beside
// their targets (hidden names `.NAME.flexvi-PID-N`), and Commit() renames them all onto
// their targets; an exception, or a destructor without Commit(), removes them all.
// Since a target only ever changes by rename(2), a crash or SIGKILL at any moment leaves
// each file either old or new, never truncated. SIGINT, SIGTERM and SIGHUP (with
// RemoveTemporariesOnInterrupt) remove the temporaries and never split a Commit(); only
// SIGKILL or a power cut during Commit()'s renames (microseconds) can leave some outputs
// new and others old. A SIGKILL leaves hidden temporaries; the next run that writes the
// same output removes those of processes that no longer exist.
//
// A declared folder collects per-image outputs and an experiment's files; it is created
// only at Commit(): when it is absent, its staging folder is renamed onto it whole.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace flexvi {

class OutputSet {
 public:
  OutputSet() = default;
  ~OutputSet();
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;

  // Declares the output file `path`; throws flexvi::Error when it cannot be written or
  // is not a regular file, or was declared before.
  void AddFile(const std::string& path);
  // Declares the output folder `path`: absent (its parent folder exists and is writable)
  // or a writable folder. Files written into it replace same-named files only.
  void AddFolder(const std::string& path);

  // Stages `contents` for a declared file, or for `folder/name` inside a declared folder
  // (`name` may hold subfolders). Writing one path twice is refused (two inputs with one
  // output name would otherwise lose one silently).
  void Write(const std::string& path, const std::string& contents);
  // The staging folder of the declared folder `folder`, for a program that writes files
  // into it (gnuplot); what it holds at Commit() is committed.
  std::string StagingFolder(const std::string& folder);

  // Moves every staged output onto its target (checking the targets again first) and
  // creates declared folders. Throws flexvi::Error, and removes every temporary, when a
  // target can no longer be replaced.
  void Commit();
  // Removes every staged temporary; the destructor does this unless Commit() succeeded.
  void Discard();

 private:
  struct Folder {
    std::string staging;  // empty until first used
    bool existed = false;
  };
  std::string Key(const std::string& path) const;
  std::map<std::string, std::string> files_;     // declared path -> staged temporary ("" none)
  std::map<std::string, Folder> folders_;        // declared folder -> its staging
  std::map<std::string, std::string> keys_;      // normalised path -> declared path
  bool committed_ = false;
};

// For a program's main(), before it starts any thread: SIGINT, SIGTERM and SIGHUP then
// remove every staged temporary (waiting for a Commit() under way to finish), print one
// line on stderr and end the process with exit code 128 + the signal.
void RemoveTemporariesOnInterrupt();

// A temporary outside any OutputSet (gnuplot's working folder, a file or a folder) that an
// interrupt as above removes too; unregistered when its owner has removed it.
void RegisterTemporary(const std::string& path);
// mkdtemp(pattern) and RegisterTemporary, under the interrupt's lock; "" when it fails.
std::string CreateTemporaryFolder(const std::string& pattern);
void UnregisterTemporary(const std::string& path);

// For a program that stops cleanly on a signal (flexvi serve): with a handler set, the
// first SIGINT, SIGTERM or SIGHUP calls handler(signal) on the signal thread (an ordinary
// thread, not a signal handler) and the program goes on; a second one ends it as above.
// nullptr restores the default.
void SetInterruptHandler(void (*handler)(int));

// Inputs, which no output may replace. While recording is on (the command line's main()
// turns it on; the service and the Python module leave it off), every file ReadFile and
// its relatives read or check (core/files.h) is recorded, from any thread; OutputSet
// refuses an output that is one of them (the same device and inode, or the same path with
// links resolved) when it is declared, when a file of a declared folder is written, and
// again at Commit(): `-o img_000.png` among the images, `--out-dir .` beside them.
void RecordInputs(bool on);
// Records `path` (which names the file of device `dev`, inode `ino`) as an input.
void RecordInput(const std::string& path, uint64_t dev, uint64_t ino);
// Throws flexvi::Error, naming both, when the output `path` is a recorded input.
void RequireNotAnInput(const std::string& path);

// Throws flexvi::Error unless `path` may be written as an output file: its folder exists
// and is writable, and it is absent or a regular file (never a link, FIFO or device).
void CheckOutputFile(const std::string& path);

}  // namespace flexvi
