#include "flexvi/core/files.h"
#include "flexvi/testing/sparse_file.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <future>

#include "flexvi/core/error.h"
#include "flexvi/core/parallel.h"
#include "flexvi/testing/error_of.h"

namespace fs = std::filesystem;

namespace flexvi {
namespace {

// The header of an 8 x 8 PNG (what ImageSizeFromHeader reads).
const std::string kPng8x8(
    "\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR\0\0\0\x08\0\0\0\x08\x08\0\0\0\0", 29);

class FilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("flexvi_files_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(FilesTest, AtomicWriteReplacesAndLeavesNoTemporary) {
  const std::string path = (dir_ / "a.yaml").string();
  WriteFileAtomically(path, "one");
  WriteFileAtomically(path, "two");
  EXPECT_EQ(ReadFile(path), "two");
  int entries = 0;
  for (auto& e : fs::directory_iterator(dir_)) (void)e, ++entries;
  EXPECT_EQ(entries, 1);
}

TEST_F(FilesTest, AtomicWriteIntoMissingFolderThrows) {
  EXPECT_THROW(WriteFileAtomically((dir_ / "no" / "a.yaml").string(), "x"), Error);
}

TEST_F(FilesTest, ExpandsGlobFolderAndList) {
  for (const char* n : {"b.png", "a.png", "c.txt"}) WriteFileAtomically((dir_ / n).string(), n);
  auto globbed = ExpandImageSet((dir_ / "*.png").string());
  ASSERT_EQ(globbed.size(), 2u);
  EXPECT_EQ(fs::path(globbed[0]).filename(), "a.png");
  EXPECT_EQ(ExpandImageSet(dir_.string()).size(), 2u);
  WriteFileAtomically((dir_ / "list.txt").string(), "b.png\n# comment\na.png\n");
  auto listed = ExpandImageSet((dir_ / "list.txt").string());
  ASSERT_EQ(listed.size(), 2u);
  EXPECT_EQ(fs::path(listed[0]).filename(), "b.png");  // The list's order is kept.
}

TEST_F(FilesTest, RefusesAnImageGivenTwiceByPathOrByContent) {
  for (const char* n : {"a.png", "b.png"}) WriteFileAtomically((dir_ / n).string(), n);
  fs::create_directories(dir_ / "sub");
  WriteFileAtomically((dir_ / "list.txt").string(), "a.png\nb.png\nsub/../a.png\n");
  EXPECT_THROW(ExpandImageSet((dir_ / "list.txt").string()), Error);
  fs::create_symlink(dir_ / "a.png", dir_ / "sub" / "link.png");
  EXPECT_THROW(RequireDistinctImages({(dir_ / "a.png").string(), (dir_ / "sub/link.png").string()}), Error);
  EXPECT_NO_THROW(RequireDistinctImages({(dir_ / "a.png").string(), (dir_ / "b.png").string()}));
  WriteFileAtomically((dir_ / "copy.png").string(), "a.png");  // a's contents under another name
  EXPECT_THROW(ExpandImageSet((dir_ / "*.png").string()), Error);
}

// Only files of equal size can be equal; the messages are those of comparing every file.
TEST_F(FilesTest, CopiesFoundAmongFilesOfManySizes) {
  std::vector<std::string> paths;
  for (int k = 0; k < 40; ++k) {
    paths.push_back((dir_ / ("v" + std::to_string(k) + ".png")).string());
    // Sizes 100..104 shared (k < 5 and k >= 20), 105..119 each a file's own.
    WriteFileAtomically(paths.back(), std::string(99 + (k < 20 ? k : k % 5), 'x') + static_cast<char>('A' + k));
  }
  EXPECT_NO_THROW(RequireDistinctImages(paths));  // equal sizes, different bytes
  paths.push_back((dir_ / "copy.png").string());
  WriteFileAtomically(paths.back(), std::string(99 + 17, 'x') + static_cast<char>('A' + 17));
  try {
    RequireDistinctImages(paths);
    ADD_FAILURE() << "the copy of v17 was not found";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "'" + paths[17] + "' and '" + paths.back() +
                                         "' hold the same image (identical files): remove the copy");
  }
  paths.back() = (dir_ / "missing.png").string();
  try {
    RequireDistinctImages(paths);
    ADD_FAILURE() << "a missing file passed";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "cannot read '" + paths.back() + "': check that the file exists");
  }
}

TEST_F(FilesTest, BadSpecsGiveErrors) {
  EXPECT_THROW(ExpandImageSet((dir_ / "*.jpg").string()), Error);
  EXPECT_THROW(ExpandImageSet("/nonexistent_flexvi/*.png"), Error);
  WriteFileAtomically((dir_ / "list.txt").string(), "missing.png\n");
  EXPECT_THROW(ExpandImageSet((dir_ / "list.txt").string()), Error);
}

TEST(ParallelForTest, VisitsEveryIndexOnceAndRethrows) {
  std::vector<std::atomic<int>> hits(1000);
  ParallelFor(hits.size(), 4, [&](size_t i) { hits[i]++; });
  for (auto& h : hits) EXPECT_EQ(h.load(), 1);
  EXPECT_THROW(ParallelFor(10, 2, [](size_t i) { if (i == 3) throw Error("x"); }), Error);
}

TEST_F(FilesTest, HostileImageFoldersAndListsAreErrors) {
  // A symbolic link loop named like an image.
  fs::create_directories(dir_ / "loop");
  WriteFileAtomically((dir_ / "loop" / "a.png").string(), "x");
  fs::create_symlink(dir_ / "loop" / "b.png", dir_ / "loop" / "b.png");
  EXPECT_THROW(ExpandImageSet((dir_ / "loop").string()), Error);
  // A file name that is not UTF-8 (results name their images in JSON).
  fs::create_directories(dir_ / "latin1");
  WriteFileAtomically((dir_ / "latin1" / "bild_\xe4.png").string(), "x");
  EXPECT_THROW(ExpandImageSet((dir_ / "latin1").string()), Error);
  EXPECT_THROW(ExpandImageSet((dir_ / "latin1" / "*.png").string()), Error);
  // Pairs lists.
  const auto pairs = ParsePairsList("# l,r\n a.png , b.png\r\n\nc.png,d.png\n", "p.txt");
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0].first, "a.png");
  EXPECT_EQ(pairs[0].second, "b.png");
  EXPECT_EQ(pairs[1].second, "d.png");
  for (const char* bad : {"", "# only a comment\n", "a.png\n", "a.png,b.png,c.png\n", ",b.png\n", "a,\xff.png\n"})
    EXPECT_THROW(ParsePairsList(bad, "p.txt"), Error) << bad;
  try {
    ParsePairsList("", "p.txt");
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("names no pairs"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace flexvi

namespace flexvi {
namespace {

// A FIFO, a device, a socket or a folder is refused at once: a FIFO would block the reader
// for good, /dev/zero would never end.
TEST_F(FilesTest, OnlyRegularFilesAreRead) {
  const std::string fifo = (dir_ / "poses.json").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  auto refused = std::async(std::launch::async, [&] {
    try {
      ReadFile(fifo, kPoseFile);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("read");
  });
  if (refused.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
    ADD_FAILURE() << "reading a FIFO blocks";
    const int unblock = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);  // lets the reader go
    if (unblock >= 0) ::close(unblock);
  }
  EXPECT_EQ(refused.get(), "'" + fifo + "' is a FIFO, not a regular file: give a pose file as a file");
  EXPECT_THROW(ExpandImageSet(fifo), Error);
  for (const std::string& path : {std::string("/dev/zero"), std::string("/dev/null"), dir_.string()}) {
    try {
      ReadFile(path, kImageFile);
      ADD_FAILURE() << path << " was read";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
    }
  }
}

// The size is checked before anything is read: a sparse 3 GiB file is refused at once.
TEST_F(FilesTest, SizeLimitsHoldBeforeReading) {
  const std::string big = (dir_ / "camera.yaml").string();
  {
    const int fd = ::open(big.c_str(), O_WRONLY | O_CREAT, 0600);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::ftruncate(fd, off_t{3} << 30), 0);
    ::close(fd);
  }
  for (const ReadLimit& limit : {kCalibrationFile, kImageFile, kResultFile}) {
    try {
      ReadFile(big, limit);
      ADD_FAILURE() << "read past " << limit.max_bytes;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("holds 3.0 GiB, more than the"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(limit.what), std::string::npos) << e.what();
    }
  }
  WriteFileAtomically(big, std::string(kCalibrationFile.max_bytes, 'x'));
  EXPECT_EQ(ReadFile(big, kCalibrationFile).size(), kCalibrationFile.max_bytes);  // the limit itself is allowed
  WriteFileAtomically(big, std::string(kCalibrationFile.max_bytes + 1, 'x'));
  EXPECT_THROW(ReadFile(big, kCalibrationFile), Error);
}

// Inside read roots (the service), nothing outside them is read, listed through or named,
// however the path reaches it: a link, a link to a folder, "..", a list's line, a glob, a
// worker thread.
TEST_F(FilesTest, ReadRootsHoldForLinksListsGlobsAndWorkers) {
  const fs::path root = dir_ / "root", outside = dir_ / "outside";
  fs::create_directories(root / "shots");
  fs::create_directories(outside);
  const std::string secret = "SECRET-LINE root:x:0:0";
  WriteFileAtomically((outside / "secret.txt").string(), secret + "\n");
  WriteFileAtomically((outside / "x.png").string(), secret);
  WriteFileAtomically((root / "shots" / "a.png").string(), "a");
  WriteFileAtomically((root / "shots" / "b.png").string(), "b");
  fs::create_symlink(outside / "secret.txt", root / "list.txt");
  fs::create_symlink(outside / "x.png", root / "shots" / "link.png");
  fs::create_symlink(outside, root / "elsewhere");
  WriteFileAtomically((root / "up.txt").string(), "../outside/x.png\n");
  WriteFileAtomically((root / "absolute.txt").string(), (outside / "x.png").string() + "\n");
  WriteFileAtomically((root / "good.txt").string(), "shots/a.png\nshots/b.png\n");
  const std::vector<std::string> roots = {fs::canonical(root).string()};
  const std::string r = roots[0];
  const ScopedReadRoots scope(&roots);

  auto refused = [&](const std::function<void()>& f, const std::string& expected, bool named_by_caller = false) {
    try {
      f();
      ADD_FAILURE() << "not refused: " << expected;
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(expected), std::string::npos) << m;
      EXPECT_EQ(m.find("SECRET"), std::string::npos) << m;          // no content of a refused file
      if (!named_by_caller) EXPECT_EQ(m.find(outside.string()), std::string::npos) << m;  // nothing outside named
      EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    }
  };
  refused([&] { ReadFile(r + "/list.txt", kListFile); }, "does not exist inside the service's image roots");
  refused([&] { ExpandImageSet(r + "/list.txt"); }, "matches no image files inside the service's image roots");
  refused([&] { ExpandImageSet(r + "/up.txt"); }, "line 1 names a file outside the service's image roots");
  refused([&] { ExpandImageSet(r + "/absolute.txt"); }, "line 1 names a file outside the service's image roots");
  refused([&] { ExpandImageSet(r + "/*/../../outside/*.png"); }, "must not hold '..'");
  refused([&] { ExpandImageSet(r + "/elsewhere/*.png"); }, "matches no image files inside the service's image roots");
  refused([&] { ExpandImageSet(r + "/elsewhere"); }, "matches no image files inside the service's image roots");
  refused([&] { ExpandImageSet(r + "/shots"); }, "'" + r + "/shots/link.png' does not exist inside");
  // Wildcards that stand for "..", and escapes: nothing outside is listed or counted.
  for (const std::string& spec : {r + "/shots/.[.]/.[.]/outside/*.png", r + "/shots/.*/x.png", r + "/.?/outside/x.png",
                                  r + "/shots/\\.\\./\\.\\./outside/x.png",})
    refused([&] { ExpandImageSet(spec); }, "must not", true);
  // A bracket does not match a leading period (FNM_PERIOD, as glob): nothing found above.
  refused([&] { ExpandImageSet(r + "/[.][.]/outside/x.png"); }, "matches no image files inside", true);
  // A type, a size or an existence outside the roots is not told either: a link inside to a
  // sparse 3 GiB file, to a FIFO and to nothing all give one message.
  {
    const int fd = ::open((outside / "huge.png").c_str(), O_WRONLY | O_CREAT, 0600);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::ftruncate(fd, off_t{3} << 30), 0);
    ::close(fd);
  }
  ASSERT_EQ(::mkfifo((outside / "fifo.png").c_str(), 0600), 0);
  for (const char* target : {"huge.png", "fifo.png", "missing.png"}) {
    fs::create_symlink(outside / target, root / "shots" / (std::string("to_") + target));
    const std::string link = r + "/shots/to_" + target;
    refused([&] { ReadFile(link, kImageFile); }, "'" + link + "' does not exist inside the service's image roots");
    WriteFileAtomically((root / "one.txt").string(), "shots/to_" + std::string(target) + "\n");
    refused([&] { ExpandImageSet(r + "/one.txt"); },
            "names no image file inside the service's image roots");
  }
  // A link's target outside is left out of a glob, unnamed and uncounted.
  EXPECT_EQ(ExpandImageSet(r + "/shots/*.png").size(), 2u);
  refused([&] { ReadFile("shots/a.png", kImageFile); }, "must be an absolute path");
  refused([&] { ReadFile((outside / "x.png").string(), kImageFile); }, "is outside the service's image roots", true);
  refused([&] {
    ParallelFor(2, 2, [&](size_t i) { ReadFile(i == 0 ? r + "/shots/a.png" : r + "/shots/link.png", kImageFile); });
  }, "does not exist inside the service's image roots");
  // What lies inside is read, by this thread and by workers.
  EXPECT_EQ(ExpandImageSet(r + "/good.txt").size(), 2u);
  EXPECT_EQ(ExpandImageSet(r + "/shots/?.png").size(), 2u);
  std::vector<std::string> read(2);
  ParallelFor(2, 2, [&](size_t i) { read[i] = ReadFile(r + (i == 0 ? "/shots/a.png" : "/shots/b.png"), kImageFile); });
  EXPECT_EQ(read[0] + read[1], "ab");
  // flexvi's own files (its cache) are read wherever they are.
  EXPECT_EQ(ReadOwnFile((outside / "x.png").string()), secret);
}

// Attack round 3: a sparse 1 GiB file is refused from its head, before it is read
// (ReadImageFile's header check, image/image_header_test.cc); files of one size are told
// apart by their first 4 MiB (a thousand sparse files were read whole for the duplicate
// check).
TEST_F(FilesTest, FilesAreRefusedFromTheirHeadAndDuplicatesByTheirStart) {
  const std::string padded = (dir_ / "padded.bin").string();
  {
    // 29 bytes, then 1 GiB of nothing.
    const int fd = ::open(padded.c_str(), O_WRONLY | O_CREAT, 0600);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::write(fd, "twenty-nine bytes of a header", 29), 29);
    ASSERT_EQ(::ftruncate(fd, off_t{1} << 30), 0);
    ::close(fd);
  }
  std::string seen_head;
  uint64_t seen_size = 0;
  EXPECT_THROW(ReadFileHeadFirst(padded, kAnyFile, 29,
                                 [&](const std::string& head, uint64_t size) {
                                   seen_head = head;
                                   seen_size = size;
                                   throw Error("refused from its head");
                                 }),
               Error);
  EXPECT_EQ(seen_head, "twenty-nine bytes of a header");
  EXPECT_EQ(seen_size, uint64_t{1} << 30);
  // A head the check accepts: the whole file, as ReadFile reads it.
  const std::string small = (dir_ / "small.bin").string();
  WriteFileAtomically(small, "0123456789");
  EXPECT_EQ(ReadFileHeadFirst(small, kAnyFile, 4,
                              [&](const std::string& head, uint64_t size) {
                                seen_head = head;
                                seen_size = size;
                              }),
            "0123456789");
  EXPECT_EQ(seen_head, "0123");
  EXPECT_EQ(seen_size, 10u);
  // Two sparse files of one size that differ at byte 1000 are distinct without being read
  // whole; two that agree in their first 4 MiB are compared whole.
  std::vector<std::string> sparse;
  for (int k = 0; k < 2; ++k) {
    sparse.push_back((dir_ / ("s" + std::to_string(k) + ".png")).string());
    const int fd = ::open(sparse.back().c_str(), O_WRONLY | O_CREAT, 0600);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::ftruncate(fd, off_t{1} << 30), 0);
    const char byte = static_cast<char>('a' + k);
    ASSERT_EQ(::pwrite(fd, &byte, 1, k == 0 ? 1000 : 1000), 1);
    ::close(fd);
  }
  EXPECT_NO_THROW(RequireDistinctImages(sparse));
  const std::string a = (dir_ / "a5.png").string(), b = (dir_ / "b5.png").string();
  std::string bytes = kPng8x8 + std::string((5 << 20) - kPng8x8.size(), 'x');
  WriteFileAtomically(a, bytes);
  bytes.back() = 'y';  // the same first 4 MiB, another end
  WriteFileAtomically(b, bytes);
  EXPECT_NO_THROW(RequireDistinctImages({a, b}));
  bytes.back() = 'x';
  WriteFileAtomically(b, bytes);
  EXPECT_THROW(RequireDistinctImages({a, b}), Error);
}

// What a ReadRecord records: every whole read on the recording thread and its ParallelFor
// workers, by path; a file read twice with other contents is refused rather than recorded
// with either hash (the service's job inputs, service_test.cc).
TEST(ReadRecordTest, HoldsWholeReadsAndRefusesAFileThatChanged) {
  const fs::path dir =
      fs::temp_directory_path() / ("flexvi_read_record_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "a.txt").string();
  WriteFileAtomically(path, "one");
  const std::string prefix_only = (dir / "c.txt").string();
  WriteFileAtomically(prefix_only, "cc");
  ReadRecord record;
  {
    const ScopedReadRecording recording(&record);
    ReadFilePrefix(prefix_only, kAnyFile, 1);  // not whole: not recorded
    ReadFile(path);
    ReadFile(path);
    EXPECT_FALSE(record.Of(path).changed);
    EXPECT_EQ(record.Of(path).bytes, 3u);
    WriteFileAtomically(path, "two!");
    ParallelFor(2, 2, [&](size_t) { ReadFile(path); });  // the workers record too
  }
  using testing::ErrorOf;
  EXPECT_EQ(
      ErrorOf([&] { record.Of(path); }),
      "'" + path + "' changed while it was being read: run again once it is written");
  EXPECT_NE(ErrorOf([&] { record.Of((dir / "b.txt").string()); }).find("was not read"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { record.Of(prefix_only); }).find("was not read"),
            std::string::npos);
  fs::remove_all(dir);
}

// Attack round 3 (issue 24), finding 1: files alike in their first 4 MiB are judged by
// their header before either is read whole (12 sparse 1 GiB files with no header held a
// worker for 5 minutes), each is hashed once (a third file equal to the second, not the
// first, was missed), and the hashing stops at a cancel.
TEST_F(FilesTest, FilesAlikeInTheirStartAreJudgedByTheirHeaderThenHashedOnce) {
  std::vector<std::string> sparse;
  for (int k = 0; k < 2; ++k) {
    sparse.push_back((dir_ / ("z" + std::to_string(k) + ".png")).string());
    ASSERT_TRUE(testing::WriteSparseFile(sparse.back(), (int64_t{1} << 30) - 1, static_cast<char>(k)));
  }
  // The header is judged by the check image/ registers (ImageHeaderTest has the real one):
  // here a stand-in that refuses every file, so nothing is read whole first.
  SetImageHeadCheck([](const std::string& path, const std::string&, uint64_t) {
    throw Error("judged " + path);
  });
  try {
    RequireDistinctImages(sparse);
    ADD_FAILURE() << "two header-less sparse files passed";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "judged " + sparse[0]);
  }
  SetImageHeadCheck(nullptr);
  const std::string a = (dir_ / "a.png").string(), b = (dir_ / "b.png").string(),
                    c = (dir_ / "c.png").string();
  std::string bytes = kPng8x8 + std::string((5 << 20) - kPng8x8.size(), 'x');
  WriteFileAtomically(a, bytes);
  bytes.back() = 'y';
  WriteFileAtomically(b, bytes);
  WriteFileAtomically(c, bytes);
  try {
    RequireDistinctImages({a, b, c});
    ADD_FAILURE() << "the copy of b.png was not found";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "'" + b + "' and '" + c +
                  "' hold the same image (identical files): remove the copy");
  }
  std::atomic<bool> cancel{true};
  const ScopedReadRoots scope(nullptr, nullptr, &cancel);
  try {
    RequireDistinctImages({a, b});
    ADD_FAILURE() << "a cancel did not stop the check";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "cancelled");
  }
}

// Finding 2: a glob through links that lead back into their folder enters no folder twice
// on one path (6 self-links and 8 levels were 6^8 paths: 68 s and 300 MB), and stops at a
// cancel.
TEST_F(FilesTest, GlobsDoNotFollowLinksBackIntoAFolderOnTheirPath) {
  fs::create_directories(dir_ / "gb" / "sub");
  for (int i = 0; i < 6; ++i)
    fs::create_symlink(".", dir_ / "gb" / ("l" + std::to_string(i)));
  WriteFileAtomically((dir_ / "gb" / "x.png").string(), "x");
  WriteFileAtomically((dir_ / "gb" / "sub" / "x.png").string(), "y");
  // Before: 6^3 + 1 paths to two files ("... are the same file").
  const auto found = ExpandImageSet((dir_ / "gb" / "*" / "x.png").string());
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0], (dir_ / "gb" / "sub" / "x.png").string());
  try {
    ExpandImageSet((dir_ / "gb" / "*" / "*" / "*" / "x.png").string());
    ADD_FAILURE() << "links were followed back";
  } catch (const Error& e) {
    // Nothing found (before: "... are the same file", 216 paths to one).
    EXPECT_EQ(std::string(e.what()).find("same file"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("matches no image files: check the glob"),
              std::string::npos)
        << e.what();
  }
  // Literal parts are the user's: "." and ".." are walked as glob(3) walks them.
  EXPECT_EQ(ExpandImageSet((dir_ / "gb" / "." / "sub" / ".." / "*.png").string()).size(),
            1u);
  std::atomic<bool> cancel{true};
  const ScopedReadRoots scope(nullptr, nullptr, &cancel);
  try {
    ExpandImageSet((dir_ / "gb" / "*" / "x.png").string());
    ADD_FAILURE() << "a cancel did not stop the glob";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "cancelled");
  }
}

// Findings 5 and 6: inside read roots, a folder's entries that lead outside them (to a
// file, to nothing, to a FIFO, to a folder) get one message; a list's or pairs list's
// lines are never quoted (the list may be a hard link to any file on the file system).
TEST_F(FilesTest, InsideRootsFolderEntriesAndListLinesTellNothing) {
  const fs::path root = dir_ / "root", outside = dir_ / "outside";
  fs::create_directories(outside / "folder.png");
  WriteFileAtomically((outside / "exists.png").string(), "x");
  ASSERT_EQ(::mkfifo((outside / "fifo.png").c_str(), 0600), 0);
  const std::vector<std::string> targets = {"exists.png", "missing.png", "fifo.png",
                                            "folder.png"};
  for (const auto& t : targets) {
    fs::create_directories(root / ("d_" + t));
    fs::create_symlink(outside / t, root / ("d_" + t) / "a.png");
  }
  WriteFileAtomically((root / "hard.txt").string(), "SECRET-LINE-ONE\n");
  WriteFileAtomically((root / "hard2.txt").string(), "SECRET,LINE,TWO\n");
  const std::vector<std::string> roots = {fs::canonical(root).string()};
  const std::string r = roots[0];
  const ScopedReadRoots scope(&roots);
  for (const auto& t : targets) {
    const std::string link = r + "/d_" + t + "/a.png";
    try {
      ExpandImageSet(r + "/d_" + t);
      ADD_FAILURE() << t;
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()),
                "'" + link +
                    "' does not exist inside the service's image roots (--image-root), "
                    "links resolved: give a file inside them")
          << t;
    }
  }
  try {
    ExpandImageSet(r + "/hard.txt");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "image list '" + r +
                  "/hard.txt' line 1 names no image file inside the service's "
                  "image roots (links resolved): fix the list");
  }
  try {
    ParsePairsList(ReadFile(r + "/hard2.txt", kListFile), r + "/hard2.txt");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "pairs list '" + r + "/hard2.txt' line 1 is not 'left,right' (one comma)");
  }
}

}  // namespace
}  // namespace flexvi
