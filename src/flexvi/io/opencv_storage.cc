#include "flexvi/io/opencv_storage.h"

#include <cctype>
#include <cmath>
#include <utility>

#include "flexvi/core/error.h"
#include "flexvi/core/text.h"

namespace flexvi {

namespace {

// OpenCV's reader names its own functions ("parseTag", "skipSpaces", "(buf)"): what each
// means in a user's words. Never its text itself (issue 24: "(nelems ==
// m.total()*m.channels())" in an error line).
std::string StorageReason(const cv::Exception& e) {
  static const std::pair<const char*, const char*> kReasons[] = {
      {"skipSpaces",
       "a tab or a stray character where YAML wants spaces (indent with spaces, no "
       "tabs)"},
      {"parseTag",
       "a malformed XML tag, or a DOCTYPE or entity, which a camera file has none of"},
      {"base64",
       "binary (base64) data, which flexvi does not read: write the numbers as a list"},
      {"Unsupported file storage format",
       "it is not YAML (first line %YAML:1.0), XML or JSON text"},
      {"Invalid data type", "a matrix's dt is not an OpenCV element type, d for doubles"},
      {"readRawData", "a matrix's data is not a plain list of numbers"},
      {"nelems", "a matrix's data does not hold rows x cols numbers"},
      {"buf", "it ends where a value or a closing bracket is due"},
  };
  const std::string text = std::string(e.err) + " " + e.func;
  for (const auto& [opencv, reason] : kReasons)
    if (text.find(opencv) != std::string::npos) return reason;
  return "its text is not valid OpenCV YAML, XML or JSON";
}

}  // namespace

void CheckStorageShape(const std::string& text, const std::string& source) {
  Require(text.size() <= kMaxStorageFileBytes,
          Quote(source) + " is " + std::to_string(text.size()) + " bytes; a camera or stereo file is at most " +
              std::to_string(kMaxStorageFileBytes) + ": give the calibration file");
  const std::string deep = Quote(source) + " nests deeper than " + std::to_string(kMaxStorageNesting) +
                           " levels: not a camera or stereo file";
  int brackets = 0, elements = 0;
  bool line_start = true;
  int indent = 0, dashes = 0;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      line_start = true;
      indent = dashes = 0;
      continue;
    }
    if (line_start) {
      // Block nesting: indentation and "- - -" sequences at the start of a line.
      if (c == ' ') {
        Require(++indent <= 4 * kMaxStorageNesting, deep);
        continue;
      }
      if (c == '-' && i + 1 < text.size() && (text[i + 1] == ' ' || text[i + 1] == '\n')) {
        Require(++dashes <= kMaxStorageNesting, deep);
        ++indent;
        continue;
      }
      line_start = false;
    }
    switch (c) {
      case '#':  // A YAML comment runs to the end of the line.
        while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
        break;
      case '"':
      case '\'': {  // Quoted scalars: skip to the closing quote on the same line.
        const char quote = c;
        while (i + 1 < text.size() && text[i + 1] != quote && text[i + 1] != '\n') {
          if (text[i + 1] == '\\' && quote == '"' && i + 2 < text.size()) ++i;
          ++i;
        }
        if (i + 1 < text.size() && text[i + 1] == quote) ++i;
        break;
      }
      case '[':
      case '{':
        Require(++brackets <= kMaxStorageNesting, deep);
        break;
      case ']':
      case '}':
        --brackets;
        break;
      case '<':
        if (i + 1 < text.size() && text[i + 1] == '/') {
          --elements;
        } else if (i + 1 < text.size() && std::isalpha(static_cast<unsigned char>(text[i + 1]))) {
          Require(++elements <= kMaxStorageNesting, deep);
        }
        break;
      case '/':
        if (i + 1 < text.size() && text[i + 1] == '>') --elements;
        break;
      default:
        break;
    }
  }
}

cv::FileStorage OpenStorage(const std::string& text, const std::string& source) {
  CheckStorageShape(text, source);
  // OpenCV's parsers read C strings: a NUL or other control byte inside the text makes its
  // XML parser read past the buffer (found by fuzz_camera_yaml). A text file has none.
  for (const char c : text) {
    const unsigned char u = static_cast<unsigned char>(c);
    Require(u >= 0x20 || c == '\n' || c == '\r' || c == '\t',
            Quote(source) + " holds control bytes (byte " + std::to_string(u) +
                "): not a camera or stereo text file");
  }
  const std::string cannot =
      "cannot parse " + Quote(source) + " as an OpenCV YAML/XML file: ";
  const std::string what_to_do =
      "; give a camera or stereo file that flexvi or OpenCV wrote";
  Require(text.find_first_not_of(" \t\r\n") != std::string::npos,
          cannot + "it is empty" + what_to_do);
  cv::FileStorage fs;
  std::string reason = "it is not OpenCV YAML, XML or JSON";
  bool top_is_map = false;
  try {
    fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    // Keys are looked up in the top-level node, which OpenCV asserts to be a map (found
    // by fuzz_stereo_yaml: a top-level sequence threw from FileNode::operator[]).
    top_is_map = fs.isOpened() && fs.root().isMap();
  } catch (const cv::Exception& e) {
    reason = StorageReason(e);
  } catch (const std::exception&) {  // OpenCV's parser lets std::length_error out (fuzz_camera_yaml)
    fs.release();
    reason = "its text is not valid OpenCV YAML, XML or JSON";
  }
  Require(fs.isOpened(), cannot + reason + what_to_do);
  Require(top_is_map, "cannot parse " + Quote(source) + " as a camera or stereo file (its top level is not a map of keys)");
  return fs;
}

Eigen::MatrixXd ReadStorageMatrix(const cv::FileStorage& fs, const std::string& key, int rows, int cols,
                                  const std::string& source) {
  const std::string want = rows > 0 ? std::to_string(rows) + "x" + std::to_string(cols) : "small";
  const std::string bad = Quote(source) + " has no " + want + " matrix " + key;
  const cv::FileNode node = fs[key];
  Require(!node.empty() && node.isMap(), bad);
  // Checked before OpenCV allocates rows x cols.
  const cv::FileNode r = node["rows"], c = node["cols"];
  Require(r.isInt() && c.isInt(), bad);
  const int nr = static_cast<int>(r), nc = static_cast<int>(c);
  Require(nr >= 1 && nc >= 1 && nr <= 16 && nc <= 16, bad + " (it is " + std::to_string(nr) + "x" +
                                                           std::to_string(nc) + ")");
  // The data checked here, so that the reason is flexvi's ("has 3 numbers, needs 9").
  const cv::FileNode data = node["data"];
  const std::string fix = ": check the file (data: [ ... ] with rows x cols numbers)";
  Require(data.isSeq(), bad + " (its data is not a list of numbers)" + fix);
  for (const auto& e : data)
    Require(e.isInt() || e.isReal(),
            bad + " (its data holds a value that is not a number)" + fix);
  Require(data.size() == static_cast<size_t>(nr) * nc,
          bad + " (its data has " + std::to_string(data.size()) + " numbers; " +
              std::to_string(nr) + "x" + std::to_string(nc) + " needs " +
              std::to_string(nr * nc) + ")" + fix);
  cv::Mat m;
  try {
    node >> m;
  } catch (const cv::Exception& e) {
    throw Error(bad + " (" + StorageReason(e) + ")" + fix);
  }
  Require(!m.empty() && m.channels() == 1, bad);
  Require(rows < 0 || (m.rows == rows && m.cols == cols),
          bad + " (it is " + std::to_string(m.rows) + "x" + std::to_string(m.cols) + ")");
  m.convertTo(m, CV_64F);
  Eigen::MatrixXd out(m.rows, m.cols);
  for (int i = 0; i < m.rows; ++i)
    for (int j = 0; j < m.cols; ++j) out(i, j) = m.at<double>(i, j);
  Require(out.allFinite(), Quote(source) + ": " + key + " holds NaN or infinity");
  return out;
}

int ReadStorageInt(const cv::FileStorage& fs, const std::string& key, int min, int max,
                   const std::string& source, bool* found) {
  const cv::FileNode node = fs[key];
  *found = !node.empty();
  if (!*found) return 0;
  Require(node.isInt() || node.isReal(), Quote(source) + ": " + key + " is not a number");
  const double v = node.real();
  Require(std::isfinite(v) && v == std::floor(v) && v >= min && v <= max,
          Quote(source) + ": " + key + " must be a whole number in " + std::to_string(min) + ".." +
              std::to_string(max));
  return static_cast<int>(v);
}

std::string ReadStorageWord(const cv::FileStorage& fs, const std::string& key, const std::string& source) {
  const cv::FileNode node = fs[key];
  if (node.empty()) return "";
  Require(node.isString(), Quote(source) + ": " + key + " is not a string");
  const std::string s = node.string();
  bool word = !s.empty() && s.size() <= 16;
  for (char ch : s) word = word && std::isalpha(static_cast<unsigned char>(ch));
  Require(word, Quote(source) + ": " + key + " " + Quote(s) + " is not a unit name (letters, e.g. mm)");
  return s;
}

}  // namespace flexvi
