#include "flexvi/core/output_set.h"

#include <dirent.h>
#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <cstdlib>
#include <mutex>
#include <set>
#include <thread>

#include "flexvi/core/error.h"
#include "flexvi/core/finite_check.h"

namespace fs = std::filesystem;

namespace flexvi {

namespace {

// Every temporary that exists right now (staged files and staging folders), so that an
// interrupt (SIGINT, SIGTERM, SIGHUP) removes them before the process ends. Commit()
// holds the lock across its renames, so an interrupt waits for a commit to finish:
// the outputs are then all new, or (interrupted before it) all old.
struct TemporaryRegistry {
  std::recursive_mutex mutex;
  std::set<std::string> paths;
};

TemporaryRegistry& Registry() {
  static TemporaryRegistry* registry = new TemporaryRegistry;  // never destroyed: used at exit
  return *registry;
}

void Register(const std::string& path) {
  std::lock_guard<std::recursive_mutex> lock(Registry().mutex);
  Registry().paths.insert(path);
}

void Unregister(const std::string& path) {
  std::lock_guard<std::recursive_mutex> lock(Registry().mutex);
  Registry().paths.erase(path);
}

// Removes the hidden temporaries `.NAME.flexvi-PID-N` (files or folders) in `folder`
// that a flexvi process killed by SIGKILL left behind: only those whose process no
// longer exists, so that a concurrent run's temporaries are never touched.
void RemoveStaleTemporaries(const std::string& folder, const std::string& name) {
  const std::string prefix = "." + name + ".flexvi-";
  DIR* dir = ::opendir(folder.c_str());
  if (!dir) return;
  std::vector<std::string> stale;
  while (const dirent* e = ::readdir(dir)) {
    const std::string entry = e->d_name;
    if (entry.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rest = entry.substr(prefix.size());
    const size_t dash = rest.find('-');
    if (dash == 0 || dash == std::string::npos || dash > 9) continue;
    if (rest.find_first_not_of("0123456789-") != std::string::npos) continue;
    const pid_t pid = static_cast<pid_t>(std::stol(rest.substr(0, dash)));
    if (pid <= 0 || pid == ::getpid()) continue;
    if (::kill(pid, 0) == 0 || errno != ESRCH) continue;
    stale.push_back((fs::path(folder) / entry).string());
  }
  ::closedir(dir);
  for (const auto& path : stale) {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
}

std::string WithoutTrailingSlashes(std::string path) {
  while (path.size() > 1 && path.back() == '/') path.pop_back();
  return path;
}

std::string ParentOf(const std::string& path) {
  const std::string parent = fs::path(path).parent_path().string();
  return parent.empty() ? "." : parent;
}

void CheckParentFolder(const std::string& path) {
  const std::string parent = ParentOf(path);
  struct stat st;
  Require(::stat(parent.c_str(), &st) == 0 && S_ISDIR(st.st_mode),
          "cannot write '" + path + "': folder '" + parent + "' does not exist (create it first)");
  Require(::access(parent.c_str(), W_OK) == 0,
          "cannot write '" + path + "': folder '" + parent + "' is not writable");
}

// Refuses anything but an absent path or a regular file, without following links.
void CheckReplaceable(const std::string& path) {
  struct stat st;
  if (::lstat(path.c_str(), &st) != 0) return;
  Require(!S_ISLNK(st.st_mode), "will not write '" + path +
                                    "': it is a symbolic link (flexvi replaces only regular files; "
                                    "give the path of the file itself or a new name)");
  Require(!S_ISDIR(st.st_mode), "will not write '" + path + "': it is a folder (give a file name)");
  Require(S_ISREG(st.st_mode), "will not write '" + path +
                                   "': it is not a regular file (a FIFO, socket or device node); "
                                   "give the path of a regular file");
}

// Temporary names are unique per process (pid) and per call (counter), so that threads
// and concurrent flexvi runs never share one; O_EXCL makes sure.
std::string TemporaryName(const std::string& target) {
  static std::atomic<unsigned long> counter{0};
  const fs::path p(target);
  return (p.parent_path() / ("." + p.filename().string() + ".flexvi-" + std::to_string(::getpid()) + "-" +
                             std::to_string(counter++)))
      .string();
}

// Writes `contents` into the new file `fd` (created by the caller), closes it, and
// removes `tmp` on failure.
void WriteNewFile(int fd, int open_error, const std::string& tmp, const std::string& target,
                  const std::string& contents) {
  Require(fd >= 0, "cannot write '" + target + "': " + std::strerror(open_error) +
                       " (check that its folder exists and is writable)");
  size_t done = 0;
  int error = 0;
  while (done < contents.size()) {
    const ssize_t n = ::write(fd, contents.data() + done, contents.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      error = errno ? errno : EIO;
      break;
    }
    done += static_cast<size_t>(n);
  }
  if (::close(fd) != 0 && !error) error = errno;
  if (error) {
    ::unlink(tmp.c_str());
    throw Error("writing '" + target + "' failed (" + std::strerror(error) + "; disk full?): nothing was written");
  }
}

// A new file (never an existing one); *error is errno when it cannot be created.
int CreateNewFile(const std::string& tmp, int* error) {
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  *error = fd < 0 ? errno : 0;
  return fd;
}

void MakeFolder(const std::string& path) {
  Require(::mkdir(path.c_str(), 0777) == 0 || errno == EEXIST,
          "cannot create folder '" + path + "': " + std::strerror(errno));
}

// Files below `root`, as paths relative to it.
std::vector<std::string> FilesBelow(const std::string& root) {
  std::vector<std::string> out;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(root, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (it->is_regular_file(ec) && !it->is_symlink(ec)) out.push_back(it->path().lexically_relative(root).string());
  }
  return out;
}

// The inputs recorded (RecordInputs): by device and inode, and by resolved path.
struct InputRegistry {
  std::mutex mutex;
  std::atomic<bool> on{false};
  std::map<std::pair<uint64_t, uint64_t>, std::string> by_file;
  std::map<std::string, std::string> by_resolved;
};

InputRegistry& Inputs() {
  static InputRegistry* inputs = new InputRegistry;  // never destroyed: used at exit
  return *inputs;
}

}  // namespace

void RecordInputs(bool on) { Inputs().on = on; }

void RecordInput(const std::string& path, uint64_t dev, uint64_t ino) {
  InputRegistry& in = Inputs();
  if (!in.on.load()) return;
  std::error_code ec;
  const fs::path resolved = fs::weakly_canonical(path, ec);
  std::lock_guard<std::mutex> lock(in.mutex);
  in.by_file.emplace(std::make_pair(dev, ino), path);
  if (!ec) in.by_resolved.emplace(resolved.string(), path);
}

void RequireNotAnInput(const std::string& path) {
  InputRegistry& in = Inputs();
  if (!in.on.load()) return;
  struct stat st;
  const bool exists = ::stat(path.c_str(), &st) == 0;
  std::error_code ec;
  const fs::path resolved = fs::weakly_canonical(path, ec);
  std::lock_guard<std::mutex> lock(in.mutex);
  const std::string* input = nullptr;
  if (exists) {
    const auto it = in.by_file.find(
        {static_cast<uint64_t>(st.st_dev), static_cast<uint64_t>(st.st_ino)});
    if (it != in.by_file.end()) input = &it->second;
  }
  if (!input && !ec) {
    const auto it = in.by_resolved.find(resolved.string());
    if (it != in.by_resolved.end()) input = &it->second;
  }
  Require(!input, "will not write '" + path + "': it is the input '" +
                      (input ? *input : "") +
                      "' (the same file), which the output would destroy: give the "
                      "output another name");
}

void CheckOutputFile(const std::string& path) {
  Require(!path.empty(), "no output file given");
  Require(path.back() != '/' && fs::path(path).filename() != "." && fs::path(path).filename() != "..",
          "output '" + path + "' names a folder: give a file name");
  CheckReplaceable(path);
  CheckParentFolder(path);
}

namespace {

void CheckOutputFolder(const std::string& path) {
  Require(!path.empty(), "no output folder given");
  struct stat st;
  if (::stat(path.c_str(), &st) == 0) {
    Require(S_ISDIR(st.st_mode), "output folder '" + path + "' exists and is not a folder: give another path");
    Require(::access(path.c_str(), W_OK) == 0, "output folder '" + path + "' is not writable");
    return;
  }
  CheckReplaceable(path);  // a dangling link
  CheckParentFolder(path);
}

}  // namespace

OutputSet::~OutputSet() {
  if (!committed_) Discard();
}

std::string OutputSet::Key(const std::string& path) const {
  std::error_code ec;
  const fs::path abs = fs::absolute(path, ec);
  return WithoutTrailingSlashes((ec ? fs::path(path) : abs).lexically_normal().string());
}

void OutputSet::AddFile(const std::string& path) {
  CheckOutputFile(path);
  RequireNotAnInput(path);
  RemoveStaleTemporaries(ParentOf(path), fs::path(path).filename().string());
  const auto [it, inserted] = keys_.emplace(Key(path), path);
  Require(inserted, "'" + path + "' is given as two outputs: give each output its own name");
  files_[path] = "";
}

void OutputSet::AddFolder(const std::string& given) {
  const std::string path = WithoutTrailingSlashes(given);
  CheckOutputFolder(path);
  RemoveStaleTemporaries(ParentOf(path), fs::path(path).filename().string());
  if (fs::is_directory(path)) RemoveStaleTemporaries(path, "staging");
  const auto [it, inserted] = keys_.emplace(Key(path), path);
  Require(inserted, "'" + path + "' is given as two outputs: give each output its own name");
  struct stat st;
  folders_[path].existed = ::stat(path.c_str(), &st) == 0;
}

std::string OutputSet::StagingFolder(const std::string& given) {
  const std::string path = WithoutTrailingSlashes(given);
  auto it = folders_.find(path);
  Require(it != folders_.end(), "internal: output folder '" + path + "' was not declared");
  Folder& f = it->second;
  if (f.staging.empty()) {
    // Inside an existing folder (the renames stay on its file system), else beside it.
    const std::string name = f.existed ? TemporaryName(path + "/staging") : TemporaryName(path);
    const std::lock_guard<std::recursive_mutex> lock(Registry().mutex);  // see Write()
    Register(name);
    MakeFolder(name);
    f.staging = name;
  }
  return f.staging;
}

void OutputSet::Write(const std::string& path, const std::string& contents) {
  if (IsCheckedTextOutput(path, contents)) RequireNoNonFiniteNumbers(path, contents);
  auto file = files_.find(path);
  if (file != files_.end()) {
    Require(file->second.empty(), "'" + path + "' would be written twice: give each output its own name");
    const std::string tmp = TemporaryName(path);
    int fd = -1, error = 0;
    {
      // Created under the registry's lock, so that an interrupt removes it (it waits for
      // the lock, or holds it and the file is never created). The contents are written
      // after: an interrupt then unlinks a file still being written, which leaves nothing.
      const std::lock_guard<std::recursive_mutex> lock(Registry().mutex);
      Register(tmp);
      fd = CreateNewFile(tmp, &error);
    }
    try {
      WriteNewFile(fd, error, tmp, path, contents);
    } catch (...) {
      Unregister(tmp);
      throw;
    }
    file->second = tmp;
    return;
  }
  const std::string key = Key(path);
  for (auto& [folder, f] : folders_) {
    const std::string prefix = Key(folder) + "/";
    if (key.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string relative = key.substr(prefix.size());
    RequireNotAnInput(path);
    const fs::path staged = fs::path(StagingFolder(folder)) / relative;
    int fd = -1, error = 0;
    {
      // Subfolders and the file are created under the registry's lock: an interrupt that
      // removed the staging folder would otherwise see it created again (or a file
      // appear in it while it is being removed) and leave it behind.
      const std::lock_guard<std::recursive_mutex> lock(Registry().mutex);
      std::error_code ec;
      fs::create_directories(staged.parent_path(), ec);
      Require(!ec, "cannot write '" + path + "': " + ec.message());
      Require(!fs::exists(staged, ec), "'" + path + "' would be written twice (two inputs with the same file name?): "
                                       "give inputs distinct names");
      fd = CreateNewFile(staged.string(), &error);
    }
    WriteNewFile(fd, error, staged.string(), path, contents);
    return;
  }
  throw Error("internal: output '" + path + "' was not declared");
}

void OutputSet::Commit() {
  // An interrupt waits until every rename is done (see Registry()).
  std::lock_guard<std::recursive_mutex> lock(Registry().mutex);
  try {
    // Every target is checked before the first rename, so that a refusal changes nothing.
    for (const auto& [path, tmp] : files_) {
      if (tmp.empty()) continue;
      CheckOutputFile(path);
      RequireNotAnInput(path);
    }
    for (const auto& [path, f] : folders_) {
      CheckOutputFolder(path);
      if (f.staging.empty()) continue;
      struct stat st;
      if (::stat(path.c_str(), &st) != 0) continue;
      for (const auto& rel : FilesBelow(f.staging)) {
        CheckReplaceable(path + "/" + rel);
        RequireNotAnInput(path + "/" + rel);
      }
    }
    for (auto& [path, tmp] : files_) {
      if (tmp.empty()) continue;
      Require(std::rename(tmp.c_str(), path.c_str()) == 0,
              "cannot replace '" + path + "': " + std::strerror(errno));
      Unregister(tmp);
      tmp.clear();
    }
    for (auto& [path, f] : folders_) {
      struct stat st;
      const bool exists = ::stat(path.c_str(), &st) == 0;
      if (f.staging.empty()) {
        if (!exists) MakeFolder(path);
        continue;
      }
      if (!exists) {
        Require(std::rename(f.staging.c_str(), path.c_str()) == 0,
                "cannot create folder '" + path + "': " + std::strerror(errno));
        Unregister(f.staging);
        f.staging.clear();
        continue;
      }
      for (const auto& rel : FilesBelow(f.staging)) {
        const fs::path target = fs::path(path) / rel;
        std::error_code ec;
        fs::create_directories(target.parent_path(), ec);
        Require(!ec, "cannot create folder '" + target.parent_path().string() + "': " + ec.message());
        Require(std::rename((fs::path(f.staging) / rel).c_str(), target.c_str()) == 0,
                "cannot replace '" + target.string() + "': " + std::strerror(errno));
      }
      std::error_code ec;
      fs::remove_all(f.staging, ec);
      Unregister(f.staging);
      f.staging.clear();
    }
  } catch (...) {
    Discard();
    throw;
  }
  committed_ = true;
}

void OutputSet::Discard() {
  std::lock_guard<std::recursive_mutex> lock(Registry().mutex);
  for (auto& [path, tmp] : files_) {
    if (!tmp.empty()) {
      ::unlink(tmp.c_str());
      Unregister(tmp);
    }
    tmp.clear();
  }
  for (auto& [path, f] : folders_) {
    std::error_code ec;
    if (!f.staging.empty()) {
      fs::remove_all(f.staging, ec);
      Unregister(f.staging);
    }
    f.staging.clear();
  }
}

namespace {
std::atomic<void (*)(int)> g_stop_handler{nullptr};
}  // namespace

void RegisterTemporary(const std::string& path) { Register(path); }

std::string CreateTemporaryFolder(const std::string& pattern) {
  // Made and registered under the interrupt's lock: an interrupt between the two would
  // leave the folder behind.
  std::lock_guard<std::recursive_mutex> lock(Registry().mutex);
  std::string path = pattern;
  if (::mkdtemp(path.data()) == nullptr) return "";
  Register(path);
  return path;
}
void UnregisterTemporary(const std::string& path) { Unregister(path); }

void SetInterruptHandler(void (*handler)(int)) { g_stop_handler = handler; }

void RemoveTemporariesOnInterrupt() {
  static std::once_flag once;
  std::call_once(once, [] {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    sigaddset(&set, SIGHUP);
    // Blocked here, and so in every thread started later; one thread takes them.
    pthread_sigmask(SIG_BLOCK, &set, nullptr);
    std::thread([set] {
      int sig = 0;
      bool handled = false;
      std::chrono::steady_clock::time_point first;
      for (;;) {
        while (sigwait(&set, &sig) != 0) {
        }
        void (*handler)(int) = g_stop_handler.load();
        if (!handler) break;
        if (handled) {
          // A second signal ends the program here; one within a second of the first is the
          // same stop sent twice (to the process and its group, as `timeout` does).
          if (std::chrono::steady_clock::now() - first > std::chrono::seconds(1)) break;
          continue;
        }
        handled = true;
        first = std::chrono::steady_clock::now();
        handler(sig);
      }
      std::lock_guard<std::recursive_mutex> lock(Registry().mutex);
      for (const auto& path : Registry().paths) {
        std::error_code ec;
        fs::remove_all(path, ec);
      }
      const char* text = "flexvi: interrupted: outputs not yet written were discarded\n";
      [[maybe_unused]] const ssize_t n = ::write(2, text, std::strlen(text));
      ::_exit(128 + sig);
    }).detach();
  });
}

}  // namespace flexvi
