// libFuzzer targets, one per parser of user input (built by scripts/fuzz.sh with
// -DFLEXVI_FUZZ=ON; each target is this file compiled with one FLEXVI_FUZZ_* macro).
// A parser may refuse its input only with flexvi::Error; any other exception, a crash,
// a sanitizer report, a hang or a memory blow-up is a finding.
#include <algorithm>
#include <cctype>
#include <cstddef>
#include <cstdint>
#include <regex>
#include <string>

#include <nlohmann/json.hpp>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/handeye/pose_set.h"
#include "flexvi/io/camera_yaml.h"
#include "flexvi/io/point_csv.h"
#include "flexvi/io/stereo_yaml.h"
#include "flexvi/report/report.h"
#include "flexvi/target/detect.h"
#include "flexvi/target/pattern.h"

namespace {

void Parse(const std::string& text) {
#if defined(FLEXVI_FUZZ_POSE_JSON)
  std::string unit;
  try {
    flexvi::ParseRobotPoses(text, "fuzz.json", &unit);  // --robot-poses
  } catch (const flexvi::Error&) {
  }
  flexvi::ParsePoseSetJson(text, "fuzz.json");  // --poses
#elif defined(FLEXVI_FUZZ_POSE_CSV)
  flexvi::ParsePoseSetCsv(text, "fuzz.csv");
#elif defined(FLEXVI_FUZZ_CAMERA_YAML)
  const flexvi::Camera camera = flexvi::ParseOpenCVCamera(text, "fuzz.yaml");
  if (!(camera.fx() > 0) || camera.width() < 1) __builtin_trap();  // Accepted means usable.
#elif defined(FLEXVI_FUZZ_STEREO_YAML)
  std::string unit;
  const flexvi::StereoRig rig = flexvi::ParseStereoRig(text, "fuzz.yaml", &unit);
  if (!(rig.T_right_left.translation().norm() > 0) || unit.empty()) __builtin_trap();
#elif defined(FLEXVI_FUZZ_PATTERN)
  const flexvi::Pattern p = flexvi::Pattern::Parse(text);
  if (p.columns < 2 || p.rows < 2 || !(p.spacing > 0)) __builtin_trap();
  flexvi::Pattern::Parse(p.ToString());  // What is written can be read back.
#elif defined(FLEXVI_FUZZ_PAIRS_LIST)
  if (flexvi::ParsePairsList(text, "fuzz.txt").empty()) __builtin_trap();
#elif defined(FLEXVI_FUZZ_POINT_CSV)
  flexvi::ParsePointPairsCsv(text, "fuzz.csv");
#elif defined(FLEXVI_FUZZ_CACHE_ENTRY)
  const flexvi::Pattern pattern = flexvi::Pattern::Parse("chessboard:9x7:20");
  flexvi::Detection d;
  if (flexvi::ParseCacheEntry(text, pattern, &d) && d.found &&
      static_cast<int>(d.points.size()) != pattern.NumPoints())
    __builtin_trap();  // A found entry is used as corners of every pattern point.
#elif defined(FLEXVI_FUZZ_REPORT)
  // flexvi report: JSON text to the HTML page, in memory (no gnuplot, no image read).
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception&) {
    return;  // the CLI refuses it before the report (not this target's parser)
  }
  flexvi::ReportOptions o;
  o.figures = false;
  o.read_images = false;
  std::string html;
  try {
    html = flexvi::ReportHtml(j, o);
  } catch (const flexvi::Error& e) {
    const std::string what = e.what();
    // The schema missed a field the drawing read (the backstop caught nlohmann's text),
    // or the message is not one line.
    if (what.find("lacks a field the report needs") != std::string::npos) __builtin_trap();
    if (what.find('\n') != std::string::npos || what.size() > 400) __builtin_trap();
    throw;
  }
  // No inf or nan printed, unless the input holds those letters itself (a file name).
  std::string lower = text;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  if (lower.find("inf") == std::string::npos && lower.find("nan") == std::string::npos) {
    static const std::regex bad("[^A-Za-z](inf|nan|-nan)[^A-Za-z]", std::regex::icase);
    if (std::regex_search(html, bad)) __builtin_trap();
  }
#else
#error "define one FLEXVI_FUZZ_* target"
#endif
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    Parse(std::string(reinterpret_cast<const char*>(data), size));
  } catch (const flexvi::Error&) {
    // The expected refusal.
  }
  return 0;
}
