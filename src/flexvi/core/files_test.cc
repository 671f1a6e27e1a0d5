#include "flexvi/core/files.h"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>

#include "flexvi/core/error.h"
#include "flexvi/core/parallel.h"

namespace fs = std::filesystem;

namespace flexvi {
namespace {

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
