// The calibrations `flexvi serve` runs: a `calibrate` request (JSON, docs/service.md) is
// checked when it arrives (types, names, the pattern, paths inside the allowed image
// roots), and run later by a worker through the same library functions the command line
// calls (pipeline/: DetectImages, CalibrateCameraFromDetections, StereoImagePairs,
// DetectStereoPairs, CalibrateStereoFromDetections, CameraPosesFromImages,
// RunHandEyeCalibration; io/: the JSON and YAML writers). The result is a registry
// version: inputs with their content hashes, options as applied, tool version,
// uncertainty, the result (the command line's --json object, less the report's data), and
// the command line's files: a camera's OpenCV and ROS YAML, a stereo rig's OpenCV stereo
// YAML and both cameras' ROS camera_info, a hand-eye YAML.
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "flexvi/core/progress.h"
#include "flexvi/service/registry.h"

namespace flexvi {

// "flexvi 0.1.0"
std::string ToolVersion();

struct ImageRoots {
  std::vector<std::string>
      roots;  // canonical absolute folders: what files must resolve into
  // The folders as named (absolute, without a trailing '/'; a link to a folder stays a
  // link) and their canonical forms: what request paths may name.
  std::vector<std::string> named;
  // Canonicalises `folders` (each must exist and be a folder); throws flexvi::Error.
  static ImageRoots FromFolders(const std::vector<std::string>& folders);
  // Throws flexvi::Error unless `path` (absolute; an image-set specification is judged
  // lexically by its part before the first wildcard) lies in a root, as named or
  // canonical. `what` names it in the message ("images").
  void RequireInsideLexically(const std::string& path, const std::string& what) const;
  // Whether `path` exists and, links resolved, lies in a root.
  bool ResolvesInside(const std::string& path) const;
};

// Throws flexvi::Error with one line for a request the service cannot run: kind not
// camera, stereo or handeye, device missing, wrong types, unknown
// options, a bad pattern, paths outside the roots.
void CheckCalibrateRequest(const nlohmann::json& request, const ImageRoots& roots);

// The notes on how a checked request's options were read: another kind's name for an
// option (`bootstrap` for a camera, `bootstrap_samples` for hand-eye) applied as the kind's
// own. Empty when every name was the kind's.
std::vector<std::string> CalibrateRequestNotes(const nlohmann::json& request);

struct JobContext {
  std::string cache_dir;                       // detection cache; empty: none
  const std::atomic<bool>* cancel = nullptr;   // set: stop at the next progress point
  ProgressFn progress;
  int threads = 0;                             // detection and bootstrap threads; 0: all cores
};

// Runs a checked request. Returns the version to store (device, kind and every field but
// id, job_id and time). Throws flexvi::Error with the CLI's one-line texts; when
// `context.cancel` was set, the Error says "cancelled".
CalibrationRecord RunCalibrationJob(const nlohmann::json& request, const ImageRoots& roots,
                                    const JobContext& context);

}  // namespace flexvi
