#include "flexvi/core/files.h"

#include <glob.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <cctype>
#include <fstream>
#include <map>
#include <sstream>

#include "flexvi/core/error.h"
#include "flexvi/core/output_set.h"

namespace fs = std::filesystem;

namespace flexvi {

void WriteFileAtomically(const std::string& path, const std::string& contents) {
  OutputSet output;
  output.AddFile(path);
  output.Write(path, contents);
  output.Commit();
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  Require(in.good(), "cannot read '" + path + "': check that the file exists");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool FileExists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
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

std::vector<std::string> ExpandImageSet(const std::string& spec) {
  Require(!spec.empty(), "no images given: pass a glob, a folder or a list file");
  std::vector<std::string> paths;
  std::error_code ec;
  if (fs::is_directory(spec, ec)) {
    for (const auto& entry : fs::directory_iterator(spec, ec)) {
      if (entry.is_regular_file() && IsImageName(entry.path().string()))
        paths.push_back(entry.path().string());
    }
    Require(!paths.empty(), "folder '" + spec + "' holds no images (.png, .jpg, ...)");
  } else {
    const std::string ext = fs::path(spec).extension().string();
    if ((ext == ".txt" || ext == ".lst") && fs::is_regular_file(spec, ec)) {
      std::istringstream list(ReadFile(spec));
      const fs::path base = fs::path(spec).parent_path();
      std::string line;
      while (std::getline(list, line)) {
        while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
        if (line.empty() || line[0] == '#') continue;
        fs::path p(line);
        if (p.is_relative()) p = base / p;
        Require(FileExists(p.string()), "image list '" + spec + "' names '" + line +
                                            "', which does not exist: fix the list");
        paths.push_back(p.string());
      }
      Require(!paths.empty(), "image list '" + spec + "' names no images");
      RequireDistinctImages(paths);
      return paths;  // A list keeps the user's order.
    }
    glob_t g{};
    const int rc = ::glob(spec.c_str(), 0, nullptr, &g);
    if (rc == 0) {
      for (size_t i = 0; i < g.gl_pathc; ++i)
        if (FileExists(g.gl_pathv[i])) paths.push_back(g.gl_pathv[i]);
    }
    globfree(&g);
    if (paths.empty()) {
      const fs::path parent = fs::path(spec).parent_path();
      if (!parent.empty() && !fs::exists(parent, ec))
        throw Error("folder '" + parent.string() + "' does not exist: check the image path");
      throw Error("'" + spec + "' matches no image files: check the glob (quote it)");
    }
  }
  std::sort(paths.begin(), paths.end());
  RequireDistinctImages(paths);
  return paths;
}

void RequireDistinctImages(const std::vector<std::string>& paths) {
  std::map<std::string, const std::string*> by_path;
  std::map<std::pair<uint64_t, size_t>, const std::string*> by_content;
  for (const auto& p : paths) {
    std::error_code ec;
    const fs::path canonical = fs::weakly_canonical(p, ec);
    const auto [it, fresh] = by_path.emplace(ec ? p : canonical.string(), &p);
    Require(fresh, "'" + *it->second + "' and '" + p + "' are the same file: name each image once");
    const std::string bytes = ReadFile(p);
    const auto [same, fresh_content] = by_content.emplace(
        std::make_pair(Fnv1a64(bytes.data(), bytes.size()), bytes.size()), &p);
    Require(fresh_content || ReadFile(*same->second) != bytes,
            "'" + *same->second + "' and '" + p + "' hold the same image (identical files): remove the copy");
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
