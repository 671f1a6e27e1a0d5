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

std::ifstream OpenForReading(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  Require(in.good(), "cannot read '" + path + "': check that the file exists");
  return in;
}

}  // namespace

std::string ReadFile(const std::string& path) {
  std::ifstream in = OpenForReading(path);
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
    const auto comma = line.find(',');
    Require(comma != std::string::npos && line.find(',', comma + 1) == std::string::npos,
            where + " is not 'left,right' (one comma): " + Quote(line));
    const std::string l = trim(line.substr(0, comma)), r = trim(line.substr(comma + 1));
    Require(!l.empty() && !r.empty(), where + " is not 'left,right' (a name is empty): " + Quote(line));
    RequireUtf8FileName(l);
    RequireUtf8FileName(r);
    out.emplace_back(l, r);
  }
  Require(!out.empty(), "pairs list " + Quote(source) + " names no pairs: give one 'left,right' line per pair");
  return out;
}

std::vector<std::string> ExpandImageSet(const std::string& spec) {
  Require(!spec.empty(), "no images given: pass a glob, a folder or a list file");
  std::vector<std::string> paths;
  std::error_code ec;
  if (fs::is_directory(spec, ec)) {
    fs::directory_iterator it(spec, ec), end;
    Require(!ec, "cannot list folder " + Quote(spec) + " (" + ec.message() + ")");
    for (; it != end; it.increment(ec)) {
      Require(!ec, "cannot list folder " + Quote(spec) + " (" + ec.message() + ")");
      const std::string path = it->path().string();
      if (!IsImageName(path)) continue;
      std::error_code entry_ec;
      const bool regular = it->is_regular_file(entry_ec);
      // A symbolic link loop or a dangling link named like an image is refused, not skipped.
      Require(!entry_ec, "image " + Quote(path) + " cannot be opened (" + entry_ec.message() +
                             "): fix or remove it");
      if (regular) paths.push_back(path);
    }
    Require(!paths.empty(), "folder " + Quote(spec) + " holds no images (.png, .jpg, ...)");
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
        Require(FileExists(p.string()), "image list " + Quote(spec) + " names " + Quote(line) +
                                            ", which does not exist: fix the list");
        RequireUtf8FileName(p.string());
        paths.push_back(p.string());
      }
      Require(!paths.empty(), "image list " + Quote(spec) + " names no images");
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
      throw Error(Quote(spec) + " matches no image files: check the glob (quote it)");
    }
  }
  for (const auto& p : paths) RequireUtf8FileName(p);
  std::sort(paths.begin(), paths.end());
  RequireDistinctImages(paths);
  return paths;
}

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
  std::map<std::pair<uint64_t, size_t>, const std::string*> by_content;
  for (size_t i = 0; i < paths.size(); ++i) {
    const std::string& p = paths[i];
    std::error_code ec;
    const fs::path canonical = fs::weakly_canonical(p, ec);
    const auto [it, fresh] = by_path.emplace(ec ? p : canonical.string(), &p);
    Require(fresh, "'" + *it->second + "' and '" + p + "' are the same file: name each image once");
    if (sized[i] && files_of_size[sizes[i]] == 1) {
      OpenForReading(p);
      continue;
    }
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
