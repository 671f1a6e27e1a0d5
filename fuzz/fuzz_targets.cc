// libFuzzer targets, one per parser of user input (built by scripts/fuzz.sh with
// -DFLEXVI_FUZZ=ON; each target is this file compiled with one FLEXVI_FUZZ_* macro).
// A parser may refuse its input only with flexvi::Error; any other exception, a crash,
// a sanitizer report, a hang or a memory blow-up is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/handeye/pose_set.h"
#include "flexvi/io/camera_yaml.h"
#include "flexvi/io/point_csv.h"
#include "flexvi/io/stereo_yaml.h"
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
