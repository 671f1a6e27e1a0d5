#include "flexvi/core/files.h"

#include <dirent.h>
#include <fcntl.h>
#include <fnmatch.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <sstream>

#include "flexvi/core/error.h"
#include "flexvi/core/output_set.h"
#include "flexvi/core/text.h"

namespace fs = std::filesystem;

namespace flexvi {

void WriteFileAtomically(const std::string& path, const std::string& contents) {
  OutputSet output;
  output.AddFile(path);
  output.Write(path, contents);
  output.Commit();
}

namespace {

thread_local const std::vector<std::string>* t_read_roots = nullptr;
thread_local const std::vector<std::string>* t_named_roots = nullptr;  // for lexical checks
thread_local ReadRecord* t_read_record = nullptr;
thread_local const std::atomic<bool>* t_cancel = nullptr;
std::atomic<ImageHeadCheck> g_image_head_check{nullptr};

const char* KindOfFile(mode_t mode) {
  if (S_ISDIR(mode)) return "a folder";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  return "not a regular file";
}

bool LexicallyInside(const fs::path& p, const std::string& root) {
  const fs::path rel = p.lexically_relative(root);
  return !rel.empty() && *rel.begin() != "..";
}

bool InsideAnyRoot(const std::string& resolved, const std::vector<std::string>& roots) {
  for (const auto& r : roots)
    if (LexicallyInside(fs::path(resolved), r)) return true;
  return false;
}

// An open file descriptor, closed when it goes.
class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }

 private:
  int fd_;
};

// Whether `path`, links resolved, is the file (device and inode) `st` describes and lies in
// one of `roots`. realpath names the file only if it still is that one.
bool ResolvesInside(const std::string& path, const struct stat& st, const std::vector<std::string>& roots) {
  char* resolved = ::realpath(path.c_str(), nullptr);
  struct stat there;
  const bool inside = resolved && ::stat(resolved, &there) == 0 && there.st_dev == st.st_dev &&
                      there.st_ino == st.st_ino && InsideAnyRoot(resolved, roots);
  std::free(resolved);
  return inside;
}

// One message for a file that is missing and one that lies outside the roots: any
// difference would tell what exists outside them.
std::string NotInsideRoots(const std::string& path) {
  return Quote(path) + " does not exist inside the service's image roots (--image-root), links resolved: "
                       "give a file inside them";
}

// Opens `path` for reading, refusing what ReadFile refuses (docs in files.h). The file is
// first opened with O_PATH, which reads nothing and has no effect on a FIFO or device; it
// is checked against the roots (when there are any) before anything about it is said, then
// by its type and size; only then is the same file (through /proc/self/fd, else by path
// with its device and inode compared) opened for reading.
int OpenCheckedForReading(const std::string& path, const ReadLimit& limit, bool own, struct stat* st) {
  const std::vector<std::string>* roots = own ? nullptr : t_read_roots;
  if (roots) RequireLexicallyInside(*CurrentNamedReadRoots(), path, limit.what);
  Fd probe(::open(path.c_str(), O_PATH | O_CLOEXEC));
  if (probe.get() < 0) {
    if (roots) throw Error(NotInsideRoots(path));
    if (errno == ENOENT || errno == ENOTDIR) throw Error("cannot read " + Quote(path) + ": check that the file exists");
    throw Error("cannot read " + Quote(path) + " (" + std::strerror(errno) + "): check that the file exists");
  }
  struct stat checked;
  Require(::fstat(probe.get(), &checked) == 0, "cannot read " + Quote(path) + " (" + std::strerror(errno) + ")");
  if (roots) Require(ResolvesInside(path, checked, *roots), NotInsideRoots(path));
  Require(S_ISREG(checked.st_mode), Quote(path) + " is " + KindOfFile(checked.st_mode) + ", not a regular file: give " +
                                        limit.what + " as a file");
  const uint64_t size = static_cast<uint64_t>(checked.st_size);
  Require(size <= limit.max_bytes, Quote(path) + " holds " + FormatBytes(size) + ", more than the " +
                                       FormatBytes(limit.max_bytes) + " allowed for " + limit.what +
                                       ": check that it is the right file");
  // The checked file itself, not whatever the path names by now.
  const std::string self = "/proc/self/fd/" + std::to_string(probe.get());
  int fd = ::open(self.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
  if (fd < 0) fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);  // no /proc
  Require(fd >= 0, "cannot read " + Quote(path) + " (" + std::strerror(errno) + ")");
  if (::fstat(fd, st) != 0 || st->st_dev != checked.st_dev || st->st_ino != checked.st_ino ||
      !S_ISREG(st->st_mode)) {
    ::close(fd);
    throw Error(Quote(path) + " changed while it was being opened: try again");
  }
  if (!own)
    RecordInput(path, static_cast<uint64_t>(st->st_dev),
                static_cast<uint64_t>(st->st_ino));
  return fd;
}

// Reads what is left of `fd` after the `out` already read, up to `limit`.
std::string ReadRest(const std::string& path, const ReadLimit& limit, int fd, const struct stat& st, std::string out) {
  size_t got = out.size();
  out.resize(std::max<size_t>(got, static_cast<size_t>(st.st_size)));
  for (;;) {
    if (got == out.size()) {
      // A file that grew since fstat: read on, but never past the limit.
      if (out.size() > limit.max_bytes) break;
      out.resize(std::min<uint64_t>(limit.max_bytes + 1, out.size() + (uint64_t{1} << 16)));
    }
    const ssize_t n = ::read(fd, &out[got], out.size() - got);
    if (n < 0 && errno == EINTR) continue;
    Require(n >= 0, "cannot read " + Quote(path) + " (" + std::strerror(errno) + ")");
    if (n == 0) break;
    got += static_cast<size_t>(n);
  }
  out.resize(got);
  Require(got <= limit.max_bytes, Quote(path) + " holds more than the " + FormatBytes(limit.max_bytes) +
                                      " allowed for " + limit.what + ": check that it is the right file");
  return out;
}

std::string ReadChecked(const std::string& path, const ReadLimit& limit, bool own) {
  struct stat st;
  Fd fd(OpenCheckedForReading(path, limit, own, &st));
  std::string bytes = ReadRest(path, limit, fd.get(), st, std::string());
  if (!own && t_read_record) t_read_record->Add(path, bytes);
  return bytes;
}

}  // namespace

std::string ReadFile(const std::string& path, const ReadLimit& limit) { return ReadChecked(path, limit, false); }

std::string ReadOwnFile(const std::string& path, const ReadLimit& limit) { return ReadChecked(path, limit, true); }

namespace {

// The first min(size, max_bytes) bytes of `fd` (fewer if it ends sooner).
std::string ReadHead(const std::string& path, int fd, uint64_t size, uint64_t max_bytes) {
  std::string head(static_cast<size_t>(std::min(size, max_bytes)), '\0');
  size_t got = 0;
  while (got < head.size()) {
    const ssize_t n = ::read(fd, &head[got], head.size() - got);
    if (n < 0 && errno == EINTR) continue;
    Require(n >= 0, "cannot read " + Quote(path) + " (" + std::strerror(errno) + ")");
    if (n == 0) break;
    got += static_cast<size_t>(n);
  }
  head.resize(got);
  return head;
}

}  // namespace

std::string ReadFilePrefix(const std::string& path, const ReadLimit& limit, uint64_t max_bytes) {
  struct stat st;
  Fd fd(OpenCheckedForReading(path, limit, false, &st));
  return ReadHead(path, fd.get(), static_cast<uint64_t>(st.st_size), max_bytes);
}

std::string ReadFileHeadFirst(const std::string& path, const ReadLimit& limit, uint64_t head_bytes,
                              const std::function<void(const std::string& head, uint64_t size)>& check_head) {
  struct stat st;
  Fd fd(OpenCheckedForReading(path, limit, false, &st));
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  std::string head = ReadHead(path, fd.get(), size, head_bytes);
  check_head(head, size);
  std::string bytes = ReadRest(path, limit, fd.get(), st, std::move(head));
  if (t_read_record) t_read_record->Add(path, bytes);
  return bytes;
}

void RequireReadableFile(const std::string& path, const ReadLimit& limit) {
  struct stat st;
  Fd fd(OpenCheckedForReading(path, limit, false, &st));
}

ScopedReadRoots::ScopedReadRoots(const std::vector<std::string>* roots,
                                 const std::vector<std::string>* named, const std::atomic<bool>* cancel)
    : previous_(t_read_roots), previous_named_(t_named_roots), previous_cancel_(t_cancel) {
  t_read_roots = roots;
  t_named_roots = roots ? named : nullptr;
  if (cancel) t_cancel = cancel;
}
ScopedReadRoots::~ScopedReadRoots() {
  t_read_roots = previous_;
  t_named_roots = previous_named_;
  t_cancel = previous_cancel_;
}

const std::vector<std::string>* CurrentReadRoots() { return t_read_roots; }
const std::atomic<bool>* CurrentCancelFlag() { return t_cancel; }

void StopIfCancelled() {
  if (t_cancel && t_cancel->load()) throw Error("cancelled");
}

const std::vector<std::string>* CurrentNamedReadRoots() {
  return t_named_roots ? t_named_roots : t_read_roots;
}

void ReadRecord::Add(const std::string& path, const std::string& bytes) {
  const uint64_t hash = Fnv1a64(bytes.data(), bytes.size());
  const std::lock_guard<std::mutex> lock(mutex_);
  const auto [it, added] = entries_.try_emplace(path, Entry{hash, bytes.size(), false});
  if (!added && (it->second.fnv1a64 != hash || it->second.bytes != bytes.size()))
    it->second.changed = true;
}

ReadRecord::Entry ReadRecord::Of(const std::string& path) const {
  const std::lock_guard<std::mutex> lock(mutex_);
  const auto it = entries_.find(path);
  Require(it != entries_.end(),
          "internal error: input " + Quote(path) + " was not read; please report");
  Require(!it->second.changed,
          Quote(path) + " changed while it was being read: run again once it is written");
  return it->second;
}

ScopedReadRecording::ScopedReadRecording(ReadRecord* record) : previous_(t_read_record) {
  t_read_record = record;
}
ScopedReadRecording::~ScopedReadRecording() { t_read_record = previous_; }

ReadRecord* CurrentReadRecord() { return t_read_record; }

void RequireLexicallyInside(const std::vector<std::string>& roots, const std::string& path, const std::string& what) {
  Require(!roots.empty(), "the service was started without --image-root: it reads no files");
  Require(!path.empty() && path[0] == '/',
          what + " " + Quote(path) + " must be an absolute path on the server (inside --image-root)");
  // A glob's part may stand for ".." too (".*", ".[.]", "\.\."): any part that could is refused.
  Require(path.find('\\') == std::string::npos,
          what + " " + Quote(path) + " must not hold '\\': give the path inside --image-root");
  for (const auto& part : fs::path(path)) {
    const std::string text = part.string();
    Require(text != ".." && ::fnmatch(text.c_str(), "..", FNM_PERIOD) != 0 &&
                (text == "." || ::fnmatch(text.c_str(), ".", FNM_PERIOD) != 0),
            what + " " + Quote(path) + " must not hold '..' (nor a wildcard that matches it): give the path inside "
                   "--image-root");
  }
  // A glob is judged by its part before the first wildcard.
  const size_t w = path.find_first_of("*?[");
  std::string fixed = path;
  if (w != std::string::npos) fixed = path.substr(0, path.rfind('/', w) + 1);
  const fs::path p = fs::path(fixed).lexically_normal();
  for (const auto& r : roots)
    if (LexicallyInside(p, r)) return;
  throw Error(what + " " + Quote(path) + " is outside the service's image roots (--image-root)");
}

bool FileExists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

bool FileExistsForReading(const std::string& path) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return false;
  const std::vector<std::string>* roots = t_read_roots;
  return !roots || ResolvesInside(path, st, *roots);
}

bool PathExists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

void RequireWritableOutput(const std::string& path) { CheckOutputFile(path); }

namespace {

bool IsImageName(const std::string& name) {
  std::string ext = fs::path(name).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" ||
         ext == ".tif" || ext == ".tiff" || ext == ".pgm" || ext == ".ppm";
}

}  // namespace

void RequireUtf8FileName(const std::string& path) {
  Require(IsValidUtf8(path), "file name " + Quote(path) +
                                 " is not valid UTF-8 (results name their images in JSON): rename the file");
}

std::vector<std::pair<std::string, std::string>> ParsePairsList(const std::string& text,
                                                                const std::string& source) {
  std::vector<std::pair<std::string, std::string>> out;
  std::istringstream list(text);
  std::string line;
  int n = 0;
  auto trim = [](std::string s) {
    while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.pop_back();
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.erase(s.begin());
    return s;
  };
  while (std::getline(list, line)) {
    ++n;
    line = trim(line);
    if (line.empty() || line[0] == '#') continue;
    const std::string where = "pairs list " + Quote(source) + " line " + std::to_string(n);
    // Inside read roots (the service) a line's text is never quoted: the list may be a
    // hard link to any file of the file system.
    const std::string shown = t_read_roots ? "" : ": " + Quote(line);
    const auto comma = line.find(',');
    Require(comma != std::string::npos && line.find(',', comma + 1) == std::string::npos,
            where + " is not 'left,right' (one comma)" + shown);
    const std::string l = trim(line.substr(0, comma)), r = trim(line.substr(comma + 1));
    Require(!l.empty() && !r.empty(),
            where + " is not 'left,right' (a name is empty)" + shown);
    if (t_read_roots) {
      Require(IsValidUtf8(l) && IsValidUtf8(r),
              where + " is not valid UTF-8 file names: fix the list");
    } else {
      RequireUtf8FileName(l);
      RequireUtf8FileName(r);
    }
    out.emplace_back(l, r);
  }
  Require(!out.empty(), "pairs list " + Quote(source) + " names no pairs: give one 'left,right' line per pair");
  return out;
}

namespace {

// The image files of a folder: listed through the folder opened (and, inside read roots,
// checked as lying in them), so that a link swapped after the check lists nothing else.
std::vector<std::string> FolderImages(const std::string& folder, const std::vector<std::string>* roots) {
  const int dir_fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  Require(dir_fd >= 0, "cannot list folder " + Quote(folder) + " (" + std::strerror(errno) + ")");
  struct stat dir_stat;
  if (::fstat(dir_fd, &dir_stat) != 0 || (roots && !ResolvesInside(folder, dir_stat, *roots))) {
    ::close(dir_fd);
    throw Error(NotInsideRoots(folder));
  }
  DIR* dir = ::fdopendir(dir_fd);  // owns dir_fd from here
  if (!dir) {
    ::close(dir_fd);
    throw Error("cannot list folder " + Quote(folder) + " (" + std::strerror(errno) + ")");
  }
  std::vector<std::string> paths;
  std::string error;
  while (const dirent* e = ::readdir(dir)) {
    const std::string name = e->d_name;
    if (name == "." || name == ".." || !IsImageName(name)) continue;
    const std::string path = (fs::path(folder) / name).string();
    struct stat st;
    // A symbolic link loop or a dangling link named like an image is refused, not
    // skipped. Inside read roots, an entry that is missing or lies outside them (whatever
    // it is there: a file, a FIFO, a folder) gets one message: nothing outside is told.
    const bool found = ::fstatat(::dirfd(dir), name.c_str(), &st, 0) == 0;
    if (roots && (!found || !ResolvesInside(path, st, *roots))) {
      error = NotInsideRoots(path);
      break;
    }
    if (!found) {
      error = "image " + Quote(path) + " cannot be opened (" + std::strerror(errno) + "): fix or remove it";
      break;
    }
    if (S_ISREG(st.st_mode)) paths.push_back(path);
  }
  ::closedir(dir);
  Require(error.empty(), error);
  Require(!paths.empty(), "folder " + Quote(folder) + " holds no images (.png, .jpg, ...)");
  return paths;
}

}  // namespace

namespace {

// The bounds of a glob's expansion: a folder of links that lead back into it
// (`ln -s . l0` ... `l5`, then `*/*/*/*/*/*/*/*/x.png`) would otherwise list 6^8 folders.
constexpr size_t kMaxGlobFolders = 100000;  // folders listed
constexpr size_t kMaxGlobMatches = 100000;  // names matched (images of a set: far fewer)

// A glob(3) of its own (FNM_PERIOD, no braces or tildes), bounded: no folder (device,
// inode) is entered twice on one path, at most kMaxGlobFolders folders are listed and
// kMaxGlobMatches names matched, with a cancellation point a folder.
class GlobWalk {
 public:
  GlobWalk(const std::string& spec, bool no_escapes)
      : spec_(spec), no_escapes_(no_escapes) {
    std::string part;
    std::istringstream in(spec);
    while (std::getline(in, part, '/'))
      if (!part.empty()) parts_.push_back(part);
  }

  std::vector<std::string> Run() {
    const bool absolute = !spec_.empty() && spec_[0] == '/';
    std::vector<std::pair<dev_t, ino_t>> on_path;
    if (!Enter(absolute ? "/" : ".", &on_path)) return {};
    Walk(absolute ? "/" : "", 0, &on_path);
    return std::move(matches_);
  }

 private:
  static bool HasWildcard(const std::string& part) {
    return part.find_first_of("*?[") != std::string::npos;
  }

  std::string Literal(const std::string& part) const {
    if (no_escapes_) return part;
    std::string out;
    for (size_t i = 0; i < part.size(); ++i) {
      if (part[i] == '\\' && i + 1 < part.size()) ++i;
      out += part[i];
    }
    return out;
  }

  // Whether `folder` may be entered (a folder not yet on the path); adds it to the path.
  static bool Enter(const std::string& folder,
                    std::vector<std::pair<dev_t, ino_t>>* on_path) {
    struct stat st;
    if (::stat(folder.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) return false;
    const std::pair<dev_t, ino_t> id(st.st_dev, st.st_ino);
    if (std::find(on_path->begin(), on_path->end(), id) != on_path->end()) return false;
    on_path->push_back(id);
    return true;
  }

  void Found(const std::string& path) {
    Require(matches_.size() < kMaxGlobMatches,
            "images " + Quote(spec_) + " match more than " +
                std::to_string(kMaxGlobMatches) +
                " names: give a narrower glob, a folder or a list file");
    matches_.push_back(path);
  }

  // Matches parts_[index...] below `base` ("" the current folder, else ending in '/' or a
  // name).
  void Walk(const std::string& base, size_t index,
            std::vector<std::pair<dev_t, ino_t>>* on_path) {
    if (index == parts_.size()) return;
    const std::string prefix = base.empty() || base.back() == '/' ? base : base + "/";
    const std::string& part = parts_[index];
    const bool last = index + 1 == parts_.size();
    // A folder a wildcard matched is entered only if it is not on the path yet; a literal
    // part ("..", ".", a link) is the user's own and bounded by the glob's length.
    const auto descend = [&](const std::string& next, bool literal) {
      if (last) {
        Found(next);
        return;
      }
      const size_t depth = on_path->size();
      struct stat st;
      if (!literal ? Enter(next, on_path)
                   : ::stat(next.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) {
        if (literal) on_path->emplace_back(st.st_dev, st.st_ino);
        Walk(next, index + 1, on_path);
      }
      on_path->resize(depth);
    };
    if (!HasWildcard(part)) {
      const std::string next = prefix + Literal(part);
      struct stat st;
      if (::lstat(next.c_str(), &st) == 0) descend(next, true);
      return;
    }
    StopIfCancelled();
    Require(++folders_ <= kMaxGlobFolders,
            "images " + Quote(spec_) + " reach more than " +
                std::to_string(kMaxGlobFolders) +
                " folders (links that lead back into a folder?): give a narrower glob, a "
                "folder or a list file");
    DIR* dir = ::opendir(prefix.empty() ? "." : prefix.c_str());
    if (!dir) return;
    std::vector<std::string> names;
    while (const dirent* e = ::readdir(dir)) {
      const std::string name = e->d_name;
      if (name == "." || name == "..") continue;
      if (::fnmatch(part.c_str(), name.c_str(),
                    FNM_PERIOD | (no_escapes_ ? FNM_NOESCAPE : 0)) == 0)
        names.push_back(name);
      if (names.size() > kMaxGlobMatches) break;
    }
    ::closedir(dir);
    for (const auto& name : names) descend(prefix + name, false);
  }

  const std::string& spec_;
  const bool no_escapes_;
  std::vector<std::string> parts_;
  std::vector<std::string> matches_;
  size_t folders_ = 0;
};

std::vector<std::string> GlobMatches(const std::string& spec, bool no_escapes) {
  return GlobWalk(spec, no_escapes).Run();
}

}  // namespace

std::vector<std::string> ExpandImageSet(const std::string& spec) {
  Require(!spec.empty(), "no images given: pass a glob, a folder or a list file");
  const std::vector<std::string>* roots = t_read_roots;
  if (roots) RequireLexicallyInside(*CurrentNamedReadRoots(), spec, "images");
  std::vector<std::string> paths;
  std::error_code ec;
  struct stat spec_stat;
  // Inside read roots, what lies outside them does not exist: nothing about it is said.
  const bool spec_exists = ::stat(spec.c_str(), &spec_stat) == 0 && (!roots || ResolvesInside(spec, spec_stat, *roots));
  if (spec_exists && !S_ISDIR(spec_stat.st_mode) && !S_ISREG(spec_stat.st_mode))
    throw Error(Quote(spec) + " is " + KindOfFile(spec_stat.st_mode) +
                ", not an image set: give a glob, a folder or a list file");
  if (spec_exists && S_ISDIR(spec_stat.st_mode)) {
    paths = FolderImages(spec, roots);
  } else {
    const std::string ext = fs::path(spec).extension().string();
    if ((ext == ".txt" || ext == ".lst") && spec_exists) {
      // ReadFile checks the list itself against the roots before reading a byte of it.
      std::istringstream list(ReadFile(spec, kListFile));
      const fs::path base = fs::path(spec).parent_path();
      std::string line;
      int line_number = 0;
      while (std::getline(list, line)) {
        ++line_number;
        while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
        if (line.empty() || line[0] == '#') continue;
        fs::path p(line);
        if (p.is_relative()) p = base / p;
        const std::string where = "image list " + Quote(spec) + " line " + std::to_string(line_number);
        // Inside read roots a line's text is never quoted: the list may be a hard link to
        // any file of the file system, which lies inside the roots by every test there
        // is.
        if (roots) {
          Require(IsValidUtf8(p.string()),
                  where + " is not a valid UTF-8 file name: fix the list");
          try {
            RequireLexicallyInside(*CurrentNamedReadRoots(), p.string(), "image");
          } catch (const Error&) {
            throw Error(where + " names a file outside the service's image roots (--image-root): give paths inside them, "
                                "without '..'");
          }
          struct stat entry;
          Require(::stat(p.c_str(), &entry) == 0 &&
                      ResolvesInside(p.string(), entry, *roots) && S_ISREG(entry.st_mode),
                  where +
                      " names no image file inside the service's image roots (links "
                      "resolved): fix the list");
          paths.push_back(p.string());
          continue;
        }
        RequireUtf8FileName(p.string());
        struct stat entry;
        Require(::stat(p.c_str(), &entry) == 0,
                where + " names " + Quote(line) + ", which does not exist: fix the list");
        Require(S_ISREG(entry.st_mode), where + " names " + Quote(line) + ", which is " + KindOfFile(entry.st_mode) +
                                            ", not a regular file: fix the list");
        paths.push_back(p.string());
      }
      Require(!paths.empty(), "image list " + Quote(spec) + " names no images");
      RequireDistinctImages(paths);
      return paths;  // A list keeps the user's order.
    }
    for (const auto& match : GlobMatches(spec, roots != nullptr)) {
      struct stat st;
      if (::stat(match.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) continue;
      // Matches outside the roots are left out unnamed and uncounted.
      if (roots && !ResolvesInside(match, st, *roots)) continue;
      paths.push_back(match);
    }
    if (paths.empty()) {
      Require(!roots, Quote(spec) + " matches no image files inside the service's image roots (--image-root), "
                                    "links resolved: check the glob");
      const fs::path parent = fs::path(spec).parent_path();
      if (!parent.empty() && parent.string().find_first_of("*?[") == std::string::npos &&
          !fs::exists(parent, ec))
        throw Error("folder " + Quote(parent.string()) + " does not exist: check the image path");
      throw Error(Quote(spec) +
                  " matches no image files: check the glob (quote it; a link back into a "
                  "folder on "
                  "the path is not followed)");
    }
  }
  for (const auto& p : paths) RequireUtf8FileName(p);
  std::sort(paths.begin(), paths.end());
  RequireDistinctImages(paths);
  return paths;
}

namespace {

// Streams the file `path` (opened as ReadFile opens it) in chunks of 1 MiB to `chunk`, a
// cancellation point (StopIfCancelled) before each: a 1 GiB file is never held whole.
void StreamFile(const std::string& path,
                const std::function<void(const char*, size_t)>& chunk) {
  struct stat st;
  Fd fd(OpenCheckedForReading(path, kImageFile, false, &st));
  std::string buffer(size_t{1} << 20, '\0');
  uint64_t total = 0;
  for (;;) {
    StopIfCancelled();
    const ssize_t n = ::read(fd.get(), &buffer[0], buffer.size());
    if (n < 0 && errno == EINTR) continue;
    Require(n >= 0, "cannot read " + Quote(path) + " (" + std::strerror(errno) + ")");
    if (n == 0) break;
    total += static_cast<uint64_t>(n);
    Require(total <= kImageFile.max_bytes,
            Quote(path) + " holds more than the " + FormatBytes(kImageFile.max_bytes) +
                " allowed for " + kImageFile.what + ": check that it is the right file");
    chunk(buffer.data(), static_cast<size_t>(n));
  }
}

uint64_t HashOfFile(const std::string& path) {
  uint64_t hash = 1469598103934665603ULL;
  StreamFile(path, [&](const char* data, size_t n) { hash = Fnv1a64(data, n, hash); });
  return hash;
}

// Whether two files hold the same bytes, compared chunk by chunk (never whole in memory).
bool SameContents(const std::string& a, const std::string& b) {
  struct stat st_a;
  Fd fd_a(OpenCheckedForReading(a, kImageFile, false, &st_a));
  bool same = true;
  StreamFile(b, [&](const char* data, size_t n) {
    if (same)
      same = ReadHead(a, fd_a.get(), n, n).compare(0, std::string::npos, data, n) == 0;
  });
  return same && ReadHead(a, fd_a.get(), 1, 1).empty();
}

}  // namespace

void SetImageHeadCheck(ImageHeadCheck check) { g_image_head_check = check; }

void RequireDistinctImages(const std::vector<std::string>& paths) {
  // Identical contents need equal sizes: only files that share their size with another
  // are read and hashed. The others are only opened, so that an unreadable file is
  // refused here, with the same message, as when every file was read.
  std::vector<uintmax_t> sizes(paths.size(), 0);
  std::vector<bool> sized(paths.size(), false);
  std::map<uintmax_t, size_t> files_of_size;
  for (size_t i = 0; i < paths.size(); ++i) {
    std::error_code ec;
    const uintmax_t size = fs::file_size(paths[i], ec);  // an error (not a regular file): read it
    if (ec) continue;
    sizes[i] = size;
    sized[i] = true;
    ++files_of_size[size];
  }
  std::map<std::string, const std::string*> by_path;
  // Files of one size are told apart by their first 4 MiB; only those that agree there
  // are hashed whole, each once, streamed, after its header was judged as the decoder's
  // reading judges it (a sparse or padded file is refused unread), with a cancellation
  // point a MiB.
  constexpr uint64_t kHead = uint64_t{4} << 20;
  std::map<std::pair<uint64_t, size_t>, std::vector<size_t>>
      by_head;                            // (head hash, size) -> files
  std::map<size_t, uint64_t> whole_hash;  // file -> hash of all of it
  const auto hash_of = [&](size_t i) {
    const auto it = whole_hash.find(i);
    return it != whole_hash.end() ? it->second : whole_hash[i] = HashOfFile(paths[i]);
  };
  for (size_t i = 0; i < paths.size(); ++i) {
    StopIfCancelled();
    const std::string& p = paths[i];
    std::error_code ec;
    const fs::path canonical = fs::weakly_canonical(p, ec);
    const auto [it, fresh] = by_path.emplace(ec ? p : canonical.string(), &p);
    Require(fresh, "'" + *it->second + "' and '" + p + "' are the same file: name each image once");
    if (sized[i] && files_of_size[sizes[i]] == 1) {
      RequireReadableFile(p, kImageFile);
      continue;
    }
    const std::string head = ReadFilePrefix(p, kImageFile, kHead);
    std::vector<size_t>& same_head = by_head[std::make_pair(
        Fnv1a64(head.data(), head.size()), static_cast<size_t>(sizes[i]))];
    const bool whole_in_head = head.size() < kHead;
    if (!same_head.empty() && !whole_in_head) {
      // Judged before the whole of either is read (the first of the group too).
      if (const ImageHeadCheck check = g_image_head_check.load()) {
        if (same_head.size() == 1)
          check(paths[same_head[0]], ReadFilePrefix(paths[same_head[0]], kImageFile, kHead), sizes[same_head[0]]);
        check(p, head, sizes[i]);
      }
    }
    for (const size_t j : same_head) {
      bool equal;
      if (whole_in_head) {
        equal = ReadFilePrefix(paths[j], kImageFile, kHead) == head;
      } else {
        equal = hash_of(j) == hash_of(i) && SameContents(paths[j], p);
      }
      Require(!equal, "'" + paths[j] + "' and '" + p +
                          "' hold the same image (identical files): remove the copy");
    }
    same_head.push_back(i);
  }
}

namespace {

// The last run of digits in a file's stem, or -1.
long LastNumber(const std::string& path) {
  const std::string stem = fs::path(path).stem().string();
  long value = -1;
  for (size_t i = 0; i < stem.size();) {
    if (!std::isdigit(static_cast<unsigned char>(stem[i]))) { ++i; continue; }
    size_t j = i;
    while (j < stem.size() && std::isdigit(static_cast<unsigned char>(stem[j]))) ++j;
    value = std::stol(stem.substr(i, std::min<size_t>(j - i, 15)));
    i = j;
  }
  return value;
}

}  // namespace

std::vector<std::pair<std::string, std::string>> PairImagesByNumber(
    const std::vector<std::string>& left, const std::vector<std::string>& right,
    std::vector<std::string>* unmatched) {
  std::map<long, std::string> l, r;
  for (const auto* set : {&left, &right}) {
    auto& m = set == &left ? l : r;
    for (const auto& f : *set) {
      const long k = LastNumber(f);
      if (k < 0) {
        if (unmatched) unmatched->push_back(f);
        continue;
      }
      const auto [it, inserted] = m.emplace(k, f);
      Require(inserted, "'" + it->second + "' and '" + f + "' carry the same number " +
                            std::to_string(k) + ": give a pairs list instead");
    }
  }
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& [k, f] : l) {
    auto it = r.find(k);
    if (it == r.end()) {
      if (unmatched) unmatched->push_back(f);
    } else {
      out.emplace_back(f, it->second);
    }
  }
  for (const auto& [k, f] : r)
    if (!l.count(k) && unmatched) unmatched->push_back(f);
  return out;
}

uint64_t Fnv1a64(const void* data, size_t size, uint64_t seed) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  uint64_t h = seed;
  for (size_t i = 0; i < size; ++i) {
    h ^= bytes[i];
    h *= 1099511628211ULL;
  }
  return h;
}

std::string HexString(uint64_t value) {
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(value));
  return buf;
}

}  // namespace flexvi
