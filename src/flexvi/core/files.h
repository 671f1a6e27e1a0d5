// File helpers: atomic writes, reading whole files, and expanding an image-set
// specification (glob, list file or folder) into a sorted list of paths.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace flexvi {

// Writes `contents` to `path` atomically: into a temporary file beside it, then
// renamed over it, so that an error or Ctrl-C never leaves a half-written file. A single
// OutputSet (output_set.h): links, FIFOs and devices are refused, not replaced.
void WriteFileAtomically(const std::string& path, const std::string& contents);

// What a file read is for and the most it may hold, checked with fstat before a byte is
// read (docs/bad-input.md, "Stated limits").
struct ReadLimit {
  uint64_t max_bytes;
  const char* what;  // "a camera file": named in the messages
};
inline constexpr ReadLimit kImageFile{uint64_t{1} << 30, "an image"};  // 150 MP as 16-bit RGB PNM is 900 MB
inline constexpr ReadLimit kCalibrationFile{uint64_t{1} << 20, "a camera, stereo or hand-eye file"};
inline constexpr ReadLimit kPoseFile{uint64_t{64} << 20, "a pose file"};
inline constexpr ReadLimit kListFile{uint64_t{16} << 20, "an image or pairs list"};
inline constexpr ReadLimit kPointFile{uint64_t{256} << 20, "a point CSV"};
inline constexpr ReadLimit kResultFile{uint64_t{64} << 20, "a result JSON"};  // parsed, 64 MiB take up to 3 GB
inline constexpr ReadLimit kDetectionsFile{uint64_t{64} << 20, "a detections JSON"};
// flexvi's own files (detection cache entries, key files, gnuplot's output).
inline constexpr ReadLimit kOwnFile{uint64_t{1} << 30, "a file of flexvi's own"};
// Any other file (tests, tools).
inline constexpr ReadLimit kAnyFile{uint64_t{1} << 30, "a file"};

// Reads a whole regular file of at most `limit.max_bytes`. FIFOs, devices, sockets and
// folders are refused at once, without being opened for reading (a FIFO would block, a
// device never end), as are files over the limit. Inside a ScopedReadRoots the file, links
// resolved, must lie in one of the roots, checked on the file opened (no gap between the
// check and the read). Throws flexvi::Error with one line naming `path` and `limit.what`;
// the message never quotes the contents of a refused file nor names where a link leads.
std::string ReadFile(const std::string& path, const ReadLimit& limit = kAnyFile);

// The first `max_bytes` of a file, opened as ReadFile opens it.
std::string ReadFilePrefix(const std::string& path, const ReadLimit& limit, uint64_t max_bytes);

// ReadFile(path, limit) that reads the first `head_bytes` first and hands them, with the
// file's size, to `check_head`, which may throw to refuse the file before the rest is read
// (ReadImageFile, image/image_header.h: a file larger than the image its header states).
std::string ReadFileHeadFirst(const std::string& path, const ReadLimit& limit, uint64_t head_bytes,
                              const std::function<void(const std::string& head, uint64_t size)>& check_head);

// ReadFile for flexvi's own files (its cache, its temporary folders), which lie outside
// any read roots.
std::string ReadOwnFile(const std::string& path, const ReadLimit& limit = kOwnFile);

// Throws what ReadFile would throw for `path`, without reading it.
void RequireReadableFile(const std::string& path, const ReadLimit& limit);

// Limits what the calling thread (and the ParallelFor workers it starts, core/parallel.h)
// may read while it lives, and (with `cancel`, else the enclosing scope's) when it must
// stop: the long file work (ExpandImageSet's glob walk, RequireDistinctImages' hashing)
// throws Error("cancelled") once *cancel is set. It may read: ReadFile, ExpandImageSet and
// RequireDistinctImages then take only absolute paths without ".." components, lexically
// inside one of `named` (`roots` when nullptr), and open only files whose resolved path
// lies in one of `roots`. `roots` (canonical absolute folders) and `named` (the same
// folders as the user named them, a link among them, and their canonical forms) must
// outlive the scope; nullptr roots lift the limit. The service's workers run inside one
// (its --image-root folders), so that no path of a request reaches a file outside them.
class ScopedReadRoots {
 public:
  explicit ScopedReadRoots(const std::vector<std::string>* roots,
                           const std::vector<std::string>* named = nullptr,
                           const std::atomic<bool>* cancel = nullptr);
  ~ScopedReadRoots();
  ScopedReadRoots(const ScopedReadRoots&) = delete;
  ScopedReadRoots& operator=(const ScopedReadRoots&) = delete;

 private:
  const std::vector<std::string>* previous_;
  const std::vector<std::string>* previous_named_;
  const std::atomic<bool>* previous_cancel_;
};
// The calling thread's read roots (canonical), or nullptr.
const std::vector<std::string>* CurrentReadRoots();
// The folders paths are judged lexically against (RequireLexicallyInside) inside the
// calling thread's read roots, or nullptr.
const std::vector<std::string>* CurrentNamedReadRoots();
// The calling thread's cancel flag (ScopedReadRoots), or nullptr.
const std::atomic<bool>* CurrentCancelFlag();
// Throws Error("cancelled") when the calling thread's cancel flag is set.
void StopIfCancelled();
// Throws flexvi::Error unless `path` is absolute, has no ".." component and lies lexically
// in one of `roots` (the part before the first wildcard, for a glob). `what` names it.
void RequireLexicallyInside(const std::vector<std::string>& roots, const std::string& path,
                            const std::string& what);

// The size and content hash (Fnv1a64) of every file ReadFile and ReadImageFile read whole
// on the threads recording into it (ScopedReadRecording, and the ParallelFor workers they
// start), by the path as given: the service records a job's inputs from the very bytes
// the job parsed, not from a read of its own that the file may have changed between.
class ReadRecord {
 public:
  struct Entry {
    uint64_t fnv1a64 = 0;
    uint64_t bytes = 0;
    bool changed = false;  // read twice, with different contents
  };
  void Add(const std::string& path, const std::string& bytes);
  // The entry of `path`. Throws flexvi::Error when it was not read whole, or was read
  // twice with different contents (changed while the job read it).
  Entry Of(const std::string& path) const;

 private:
  mutable std::mutex mutex_;
  std::map<std::string, Entry> entries_;
};
// Records the calling thread's reads into `record` (which must outlive the scope) while
// it lives; nullptr stops recording.
class ScopedReadRecording {
 public:
  explicit ScopedReadRecording(ReadRecord* record);
  ~ScopedReadRecording();
  ScopedReadRecording(const ScopedReadRecording&) = delete;
  ScopedReadRecording& operator=(const ScopedReadRecording&) = delete;

 private:
  ReadRecord* previous_;
};
// The calling thread's read record, or nullptr.
ReadRecord* CurrentReadRecord();

// A regular file (links followed).
bool FileExists(const std::string& path);
// A regular file (links followed) that ReadFile may read: inside a ScopedReadRoots, one
// whose resolved path lies in the roots (what lies outside does not exist).
bool FileExistsForReading(const std::string& path);
// Anything at `path` (links followed): a FIFO or a device too, which ReadFile then refuses by name.
bool PathExists(const std::string& path);

// Throws flexvi::Error unless `path` can be written (its folder exists, it is absent or a
// regular file): checked before long work, so that a typo in an output path does not cost
// a whole run. The same check as OutputSet::AddFile.
void RequireWritableOutput(const std::string& path);

// Expands an image-set specification into sorted, existing file paths (inside the read
// roots, when a ScopedReadRoots is active: a match outside them is refused without being
// named):
//  - a folder: every *.png, *.jpg, *.jpeg, *.bmp, *.tif(f), *.pgm in it;
//  - a list file (ending in .txt or .lst): one path a line, relative to the file;
//  - otherwise a shell glob ("images/left_*.png").
// Throws flexvi::Error when nothing matches, a listed file is missing, an image-named
// folder entry cannot be opened (a symbolic link loop) or a name is not valid UTF-8.
std::vector<std::string> ExpandImageSet(const std::string& spec);

// Throws flexvi::Error when two of `paths` name one file (after resolving links and
// "..") or two files with identical contents (by hash, confirmed byte by byte): the same
// view counted twice would weigh double, and detecting 5,000 copies costs 5,000 times.
void RequireDistinctImages(const std::vector<std::string>& paths);
// How RequireDistinctImages judges the header of files alike in their first 4 MiB before
// it hashes them whole (a sparse or padded file refused unread): image/image_header.cc
// registers RequireImageHeaderFits when it is loaded (core cannot call image/). Without
// one, such files are hashed, streamed and cancellable, unjudged.
using ImageHeadCheck = void (*)(const std::string& path, const std::string& head, uint64_t size);
void SetImageHeadCheck(ImageHeadCheck check);
// Throws flexvi::Error unless `path` is valid UTF-8.
void RequireUtf8FileName(const std::string& path);

// A pairs list: one "left,right" line per pair ('#' comments, blanks around names
// allowed). Throws flexvi::Error naming the line for anything else, and for a list that
// names no pairs. Files are not checked here.
std::vector<std::pair<std::string, std::string>> ParsePairsList(const std::string& text,
                                                                const std::string& source);

// Pairs left and right images by the last number in their file names (cam1_014.jpg with
// cam2_014.jpg), in increasing number. Files without a partner (or without a number) go
// to `unmatched`. Throws flexvi::Error when a number appears twice in one set.
std::vector<std::pair<std::string, std::string>> PairImagesByNumber(
    const std::vector<std::string>& left, const std::vector<std::string>& right,
    std::vector<std::string>* unmatched);

// 64-bit FNV-1a hash, used to key caches by content (not cryptographic).
uint64_t Fnv1a64(const void* data, size_t size, uint64_t seed = 1469598103934665603ULL);
std::string HexString(uint64_t value);

}  // namespace flexvi
