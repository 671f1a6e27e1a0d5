// No flexvi library, program or Python module needs libopencv_imgcodecs (the NEEDED
// entries of their ELF dynamic sections), and `flexvi` reading JPEGs never loads it (the
// dynamic loader's own log, LD_DEBUG=files), while reading PNGs does.
#include <elf.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/process.h"

namespace flexvi {
namespace {

namespace fs = std::filesystem;

// The NEEDED entries of a 64-bit ELF file's dynamic section.
std::vector<std::string> NeededLibraries(const std::string& path) {
  const std::string bytes = ReadFile(path);
  Require(bytes.size() >= sizeof(Elf64_Ehdr) && std::memcmp(bytes.data(), ELFMAG, SELFMAG) == 0 &&
              bytes[EI_CLASS] == ELFCLASS64,
          path + " is not a 64-bit ELF file");
  const auto read = [&](size_t offset, void* out, size_t size) {
    Require(offset + size <= bytes.size(), path + ": ELF structure beyond the end of the file");
    std::memcpy(out, bytes.data() + offset, size);
  };
  Elf64_Ehdr header;
  read(0, &header, sizeof header);
  std::vector<Elf64_Shdr> sections(header.e_shnum);
  for (size_t i = 0; i < sections.size(); ++i)
    read(header.e_shoff + i * header.e_shentsize, &sections[i], sizeof(Elf64_Shdr));
  std::vector<std::string> needed;
  for (const Elf64_Shdr& dynamic : sections) {
    if (dynamic.sh_type != SHT_DYNAMIC) continue;
    Require(dynamic.sh_link < sections.size(), path + ": bad string table index");
    const Elf64_Shdr& strings = sections[dynamic.sh_link];
    for (size_t k = 0; k * sizeof(Elf64_Dyn) < dynamic.sh_size; ++k) {
      Elf64_Dyn entry;
      read(dynamic.sh_offset + k * sizeof(Elf64_Dyn), &entry, sizeof entry);
      if (entry.d_tag == DT_NULL) break;
      if (entry.d_tag != DT_NEEDED) continue;
      Require(entry.d_un.d_val < strings.sh_size, path + ": bad NEEDED name");
      needed.emplace_back(bytes.c_str() + strings.sh_offset + entry.d_un.d_val);
    }
  }
  return needed;
}

bool NeedsImgcodecs(const std::vector<std::string>& needed) {
  for (const auto& n : needed)
    if (n.find("libopencv_imgcodecs") != std::string::npos) return true;
  return false;
}

std::vector<std::string> Split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::istringstream in(text);
  for (std::string part; std::getline(in, part, separator);)
    if (!part.empty()) parts.push_back(part);
  return parts;
}

TEST(LinkedLibrariesTest, NoProductionBinaryNeedsOpenCvsImageCodecs) {
  // The reader against known answers: this test program links imgcodecs, flexvi_target
  // links flexvi_core and imgproc.
  const std::vector<std::string> self = NeededLibraries("/proc/self/exe");
  EXPECT_TRUE(NeedsImgcodecs(self)) << "this test links libopencv_imgcodecs";
  const std::vector<std::string> binaries = Split(FLEXVI_PRODUCTION_BINARIES, ':');
  ASSERT_GE(binaries.size(), 15u) << FLEXVI_PRODUCTION_BINARIES;
  bool saw_target = false;
  for (const auto& binary : binaries) {
    const std::vector<std::string> needed = NeededLibraries(binary);
    EXPECT_FALSE(needed.empty()) << binary;
    EXPECT_FALSE(NeedsImgcodecs(needed)) << binary << " needs libopencv_imgcodecs";
    if (fs::path(binary).filename().string().rfind("libflexvi_target.so", 0) == 0) {
      saw_target = true;
      const auto has = [&](const std::string& prefix) {
        for (const auto& n : needed)
          if (n.rfind(prefix, 0) == 0) return true;
        return false;
      };
      EXPECT_TRUE(has("libflexvi_core.so")) << binary;
      EXPECT_TRUE(has("libflexvi_image.so")) << binary;
      EXPECT_TRUE(has("libopencv_imgproc.so")) << binary;
    }
  }
  EXPECT_TRUE(saw_target);
}

// The libraries the dynamic loader opened while `flexvi args...` ran (LD_DEBUG=files
// writes one "file=NAME [0];  needed by ..." or "file=NAME [0];  dynamically loaded by"
// line per library to stderr).
struct FlexviRun {
  bool succeeded = false;
  std::string loader_log;
};
FlexviRun RunFlexvi(const fs::path& dir, std::vector<std::string> args) {
  args.insert(args.begin(), {"env", "LD_DEBUG=files", FLEXVI_BIN});
  const ProgramRun run = RunProgram(args, dir.string(), "stdout.txt", "stderr.txt");
  return {run.Succeeded(), ReadFile((dir / "stderr.txt").string())};
}

bool LoadedImgcodecs(const std::string& loader_log) {
  return loader_log.find("file=libopencv_imgcodecs") != std::string::npos;
}

TEST(LinkedLibrariesTest, FlexviReadingJpegsAndPngsNeverLoadsOpenCvsImageCodecs) {
  const fs::path dir = fs::temp_directory_path() / ("flexvi_linked_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "jpg");
  const FlexviRun version = RunFlexvi(dir, {"--version"});
  ASSERT_TRUE(version.succeeded) << version.loader_log.substr(0, 2000);
  EXPECT_NE(version.loader_log.find("file=libopencv_core"), std::string::npos) << "the loader's log is read";
  EXPECT_FALSE(LoadedImgcodecs(version.loader_log));
  // Rendered boards (written as PNG, which loads imgcodecs to encode them), as JPEGs too.
  const FlexviRun synth =
      RunFlexvi(dir, {"synth", "camera", "--out", "png", "--views", "8", "--pattern", "chessboard:9x7:20"});
  ASSERT_TRUE(synth.succeeded) << synth.loader_log.substr(0, 2000);
  EXPECT_TRUE(LoadedImgcodecs(synth.loader_log)) << "encoding PNGs loads it";
  int images = 0;
  for (const auto& entry : fs::directory_iterator(dir / "png")) {
    if (entry.path().extension() != ".png") continue;
    const cv::Mat image = cv::imread(entry.path().string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(image.empty()) << entry.path();
    ASSERT_TRUE(cv::imwrite((dir / "jpg" / entry.path().stem()).string() + ".jpg", image));
    ++images;
  }
  ASSERT_EQ(images, 8);
  const FlexviRun jpeg = RunFlexvi(
      dir, {"detect", "--images", "jpg", "--pattern", "chessboard:9x7:20", "--no-cache", "-o", "jpg.json"});
  ASSERT_TRUE(jpeg.succeeded) << jpeg.loader_log.substr(0, 2000);
  EXPECT_FALSE(LoadedImgcodecs(jpeg.loader_log)) << "detect on JPEGs";
  const FlexviRun calibrate = RunFlexvi(
      dir, {"calibrate", "camera", "--images", "jpg", "--pattern", "chessboard:9x7:20", "--no-cache", "-o", "c.yaml"});
  EXPECT_TRUE(calibrate.succeeded) << calibrate.loader_log.substr(0, 2000);
  EXPECT_FALSE(LoadedImgcodecs(calibrate.loader_log)) << "calibrate camera on JPEGs";
  const FlexviRun png = RunFlexvi(
      dir, {"detect", "--images", "png", "--pattern", "chessboard:9x7:20", "--no-cache", "-o", "png.json"});
  ASSERT_TRUE(png.succeeded) << png.loader_log.substr(0, 2000);
  EXPECT_FALSE(LoadedImgcodecs(png.loader_log)) << "detect on PNGs";
  // Other formats are OpenCV's: the log shows loading.
  fs::create_directories(dir / "bmp");
  for (const auto& entry : fs::directory_iterator(dir / "jpg"))
    ASSERT_TRUE(cv::imwrite((dir / "bmp" / entry.path().stem()).string() + ".bmp",
                            cv::imread(entry.path().string())));
  const FlexviRun bmp =
      RunFlexvi(dir, {"detect", "--images", "bmp", "--pattern", "chessboard:9x7:20",
                      "--no-cache", "-o", "bmp.json"});
  ASSERT_TRUE(bmp.succeeded) << bmp.loader_log.substr(0, 2000);
  EXPECT_TRUE(LoadedImgcodecs(bmp.loader_log)) << "detect on BMPs loads it";
  const std::string detections = ReadFile((dir / "jpg.json").string());
  EXPECT_NE(detections.find("\"found\": true"), std::string::npos) << detections.substr(0, 500);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace flexvi
