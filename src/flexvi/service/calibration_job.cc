#include "flexvi/service/calibration_job.h"

#include <climits>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <optional>
#include <tuple>
#include <set>

#include "flexvi/calib/mono_calibration.h"
#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/finite_check.h"
#include "flexvi/core/text.h"
#include "flexvi/handeye/calibrate_handeye.h"
#include "flexvi/handeye/pose_set.h"
#include "flexvi/io/calibration_json.h"
#include "flexvi/io/camera_yaml.h"
#include "flexvi/io/handeye_yaml.h"
#include "flexvi/io/stereo_yaml.h"
#include "flexvi/ops/calibrate_camera.h"
#include "flexvi/ops/calibrate_camera_json.h"
#include "flexvi/ops/calibrate_stereo.h"
#include "flexvi/ops/detection.h"
#include "flexvi/ops/options_json.h"
#include "flexvi/pipeline/camera_pipeline.h"
#include "flexvi/pipeline/handeye_calibration.h"
#include "flexvi/pipeline/image_sets.h"
#include "flexvi/pipeline/stereo_pipeline.h"
#include "flexvi/target/detect.h"
#include "flexvi/target/pattern.h"

#ifndef FLEXVI_VERSION
#define FLEXVI_VERSION "unknown"
#endif

namespace fs = std::filesystem;
using nlohmann::json;

namespace flexvi {

namespace {

constexpr size_t kMaxDeviceName = 200;
constexpr size_t kMaxPathText = 4096;

// Another kind's name for one of a kind's options -> (the kind's own name, the CLI flag).
using OptionAliases = std::map<std::string, std::pair<std::string, std::string>>;

// The request's "options" object, read with types checked and unknown names refused (the
// error lists the kind's names). A name in `aliases` is read as the kind's own name, with
// a note (notes()).
class Options {
 public:
  Options(const json& request, const std::string& kind, const std::set<std::string>& known,
          const OptionAliases& aliases = {}) {
    if (!request.contains("options")) return;
    const json& o = request.at("options");
    Require(o.is_object(), "'options' must be an object");
    for (const auto& [key, value] : o.items()) {
      const auto alias = aliases.find(key);
      if (alias != aliases.end()) {
        const std::string& own = alias->second.first;
        Require(!o.contains(own), "options '" + key + "' and '" + own + "' are one option for kind " + kind +
                                      ": give '" + own + "' only");
        options_[own] = value;
        notes_.push_back("option '" + key + "' is named '" + own + "' for kind " + kind + " (as " +
                         alias->second.second + "): applied as '" + own + "'");
        continue;
      }
      if (known.count(key) == 0) {
        std::string list;
        for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
        const std::vector<std::string> near = NearestNames(key, {known.begin(), known.end()}, 1);
        throw Error("unknown option '" + key.substr(0, 60) + "' for kind " + kind +
                    (near.empty() ? std::string() : " (did you mean '" + near[0] + "'?)") + "; its options: " + list);
      }
      options_[key] = value;
    }
  }
  // What was read otherwise than named (another kind's name for an option).
  const std::vector<std::string>& notes() const { return notes_; }
  bool Has(const std::string& key) const { return options_.contains(key); }
  // The options of `Request` among them (ops/options_json.h: each read with its type, range
  // and choices from the one table).
  template <class Request>
  void ReadInto(Request* request) const {
    json subset = json::object();
    for (const auto& name : ops::OptionNames<Request>())
      if (options_.contains(name)) subset[name] = options_[name];
    try {
      ops::OptionsFromJson(subset, request);
    } catch (const Error& e) {
      throw Error(std::string("option ") + e.what());
    }
  }
  bool Bool(const std::string& key, bool fallback) const {
    if (!options_.contains(key)) return fallback;
    Require(options_[key].is_boolean(), "option '" + key + "' must be true or false");
    return options_[key].get<bool>();
  }
  double Number(const std::string& key, double fallback, double lo, double hi) const {
    if (!options_.contains(key)) return fallback;
    Require(options_[key].is_number(), "option '" + key + "' must be a number");
    const double v = options_[key].get<double>();
    Require(std::isfinite(v) && v >= lo && v <= hi,
            "option '" + key + "' must be in [" + FormatNumber(lo) + ", " + FormatNumber(hi) + "]");
    return v;
  }
  int64_t Integer(const std::string& key, int64_t fallback, int64_t lo, int64_t hi) const {
    if (!options_.contains(key)) return fallback;
    Require(options_[key].is_number_integer(), "option '" + key + "' must be an integer");
    const int64_t v = options_[key].is_number_unsigned() && options_[key].get<uint64_t>() > INT64_MAX
                          ? INT64_MAX
                          : options_[key].get<int64_t>();
    Require(v >= lo && v <= hi, "option '" + key + "' must be in [" + std::to_string(lo) + ", " +
                                    std::to_string(hi) + "]");
    return v;
  }
  std::string Choice(const std::string& key, const std::string& fallback, const std::set<std::string>& choices) const {
    if (!options_.contains(key)) return fallback;
    Require(options_[key].is_string(), "option '" + key + "' must be a string");
    const std::string v = options_[key].get<std::string>();
    std::string list;
    for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
    Require(choices.count(v) > 0, "option '" + key + "' must be one of " + list + ", not '" + v.substr(0, 40) + "'");
    return v;
  }

 private:
  static std::string FormatNumber(double v) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%g", v);
    return buf;
  }
  json options_ = json::object();
  std::vector<std::string> notes_;
};

// A kind's option names: its Request's table (ops/), less what the request holds outside
// `options` (the inputs).
template <class Request>
std::set<std::string> OptionNamesBut(const std::set<std::string>& inputs) {
  std::set<std::string> out;
  for (const auto& name : ops::OptionNames<Request>())
    if (!inputs.count(name)) out.insert(name);
  return out;
}

// The camera request's top-level fields (not in `options`).
const std::set<std::string> kCameraInputs = {"images", "pattern"};
const std::set<std::string> kCameraOptions = OptionNamesBut<ops::CalibrateCameraRequest>(kCameraInputs);
// The stereo request's: its table's and the detection's.
std::set<std::string> StereoOptionNames() {
  std::set<std::string> out = OptionNamesBut<ops::CalibrateStereoRequest>({});
  for (const auto& name : ops::OptionNames<ops::DetectionRequest>()) out.insert(name);
  return out;
}
const std::set<std::string> kStereoOptions = StereoOptionNames();
const std::set<std::string> kHandEyeOptions = {"method",   "pairs",    "setup",          "bootstrap",     "seed",
                                               "allow_degenerate", "outliers", "detector", "opencv_corners",
                                               "min_corners"};
// The bootstrap's resamples are --bootstrap-samples for cameras and rigs and --bootstrap for
// hand-eye (the command line's flags): each kind takes the other's name too, with a note.
const OptionAliases kCameraAliases = {{"bootstrap", {"bootstrap_samples", "--bootstrap-samples"}}};
const OptionAliases kHandEyeAliases = {{"bootstrap_samples", {"bootstrap", "--bootstrap"}}};

std::string StringField(const json& request, const std::string& key, size_t max_size) {
  Require(request.contains(key), "'" + key + "' is missing");
  Require(request[key].is_string(), "'" + key + "' must be a string");
  const std::string v = request[key].get<std::string>();
  Require(!v.empty(), "'" + key + "' is empty");
  Require(v.size() <= max_size, "'" + key + "' is longer than " + std::to_string(max_size) + " characters");
  return v;
}

// The detector options every kind that reads images shares: ops::DetectionRequest, as the
// command line's --detector, --opencv-corners and --min-corners. The cache and threads come
// from the service (JobContext).
DetectorOptions ReadDetectorOptions(const Options& o, json* applied) {
  ops::DetectionRequest d;
  d.no_cache = true;  // the job sets the service's cache folder
  o.ReadInto(&d);
  applied->update(ops::OptionsToJson(d));
  return d.ToDetectorOptions();
}

// The camera request: `flexvi calibrate camera`'s (ops/calibrate_camera.h), its images
// and pattern at the top level, the rest in `options`.
struct CameraRequest {
  ops::CalibrateCameraRequest request;  // threads and cache set when the job runs
  Pattern pattern;
  json applied;  // the options as applied, for the record
};

CameraRequest ReadCameraRequest(const json& request) {
  CameraRequest c;
  c.request.images = StringField(request, "images", kMaxPathText);
  c.request.pattern = StringField(request, "pattern", 200);
  c.pattern = Pattern::Parse(c.request.pattern);
  const Options o(request, "camera", kCameraOptions, kCameraAliases);
  o.ReadInto(&c.request);
  c.request.Check();
  const CameraCalibrationChoices& s = c.request.choices;
  const MonoCalibrationOptions mono = c.request.SolverOptions();
  c.applied = {{"pattern", c.pattern.ToString()},
               {"opencv_compatible", s.opencv_compatible},
               {"rational", mono.model == DistortionModel::kRational8},
               {"fix_principal_point", mono.fix_principal_point},
               {"fix_aspect_ratio", mono.fix_aspect_ratio},
               {"zero_tangential", mono.zero_tangential},
               {"fix_k3", mono.fix_k3},
               {"board_warp", mono.estimate_board_warp},
               {"outlier_sigmas", mono.outlier_sigmas},
               {"std_dev_method", s.std_dev_method},
               {"bootstrap_samples", mono.std_dev_options.bootstrap_samples},
               {"seed", mono.std_dev_options.seed}};
  c.applied.update(ops::OptionsToJson(c.request.detection));
  if (!c.request.uncertainty_distances.empty()) c.applied["uncertainty_distance"] = c.request.uncertainty_distances;
  return c;
}

// A path field, or a JSON document given inline: (path, inline text); one is empty.
std::pair<std::string, std::string> PathOrInline(const json& request, const std::string& key,
                                                 const std::string& what) {
  Require(request.contains(key), "'" + key + "' is missing: " + what);
  const json& p = request[key];
  if (p.is_string()) return {StringField(request, key, kMaxPathText), ""};
  Require(p.is_object() || p.is_array(), "'" + key + "' must be a file path or the JSON itself (object or array)");
  return {"", p.dump()};
}

// The stereo request (the same inputs and settings as `flexvi calibrate stereo`): image
// pairs as `left` and `right` image sets paired by file number, or `pairs`, a pairs list
// file on the server or the list itself ([[left, right], ...]); with fix_intrinsics the
// kept cameras `left_camera` and `right_camera` (OpenCV YAML files on the server).
struct StereoRequest {
  Pattern pattern;
  std::string left, right;   // image sets, or
  std::string pairs_file;    // a pairs list file, or
  std::vector<std::pair<std::string, std::string>> pairs;  // the list inline
  std::string left_camera, right_camera;
  StereoCalibrationChoices choices;  // threads set when the job runs
  DetectorOptions detector;
  json applied;
};

StereoRequest ReadStereoRequest(const json& request) {
  StereoRequest r;
  r.pattern = Pattern::Parse(StringField(request, "pattern", 200));
  const bool sets = request.contains("left") || request.contains("right");
  Require(sets != request.contains("pairs"),
          "give either 'left' and 'right' (image sets paired by file number) or 'pairs' (a pairs list file, or "
          "[[left, right], ...])");
  if (sets) {
    r.left = StringField(request, "left", kMaxPathText);
    r.right = StringField(request, "right", kMaxPathText);
  } else if (request["pairs"].is_string()) {
    r.pairs_file = StringField(request, "pairs", kMaxPathText);
  } else {
    const json& p = request["pairs"];
    Require(p.is_array() && !p.empty() && p.size() <= 100000,
            "'pairs' must be a pairs list file or a non-empty list of [left, right] image paths");
    for (const json& e : p) {
      Require(e.is_array() && e.size() == 2 && e[0].is_string() && e[1].is_string(),
              "every element of 'pairs' must be [left, right], two image paths");
      const std::string a = e[0].get<std::string>(), b = e[1].get<std::string>();
      Require(!a.empty() && !b.empty() && a.size() <= kMaxPathText && b.size() <= kMaxPathText,
              "an image path of 'pairs' is empty or longer than 4096 characters");
      r.pairs.emplace_back(a, b);
    }
  }
  const Options o(request, "stereo", kStereoOptions, kCameraAliases);
  ops::CalibrateStereoRequest options;
  o.ReadInto(&options);
  r.choices = options.choices;
  StereoCalibrationChoices& c = r.choices;
  if (request.contains("left_camera") || request.contains("right_camera")) {
    r.left_camera = StringField(request, "left_camera", kMaxPathText);
    r.right_camera = StringField(request, "right_camera", kMaxPathText);
  }
  // The command line's checks, with its texts.
  Require(!c.fix_intrinsics || (!r.left_camera.empty() && !r.right_camera.empty()),
          "option fix_intrinsics needs 'left_camera' and 'right_camera' (OpenCV YAML files)");
  Require(c.fix_intrinsics || r.left_camera.empty(),
          "'left_camera' and 'right_camera' are the cameras kept with option fix_intrinsics: set it, or drop them");
  Require(!c.repeatable || !c.fix_intrinsics, "option repeatable chooses the intrinsics itself: drop fix_intrinsics");
  c.Check();
  r.applied = {{"pattern", r.pattern.ToString()},   {"opencv_compatible", c.opencv_compatible},
               {"rational", c.rational},             {"fix_intrinsics", c.fix_intrinsics},
               {"no_metric_scale", c.no_metric_scale}, {"repeatable", c.repeatable},
               {"subsets", c.subsets},               {"subset_size", c.subset_size},
               {"seed", c.seed},                     {"std_dev_method", c.std_dev_method},
               {"bootstrap_samples", c.bootstrap_samples}};
  r.detector = ReadDetectorOptions(o, &r.applied);
  return r;
}

// The hand-eye request: `poses` (a pose file on the server or the pose JSON), or, as
// `flexvi calibrate handeye --images`, `images` of the target with the camera's intrinsics
// `camera` (an OpenCV YAML file on the server), the robot's poses `robot_poses` (file or
// JSON, one T_base_flange an image, sorted file order) and the `pattern`.
struct HandEyeRequest {
  std::string poses_file, poses_text;  // one is set, or neither (images)
  std::string images, camera;
  std::string robot_file, robot_text;
  Pattern pattern;
  HandEyeCalibrationOptions options;
  DetectorOptions detector;
  json applied;
};

HandEyeRequest ReadHandEyeRequest(const json& request) {
  HandEyeRequest h;
  Require(request.contains("poses") != request.contains("images"),
          "give either 'poses' (a pose file's path, or the pose JSON itself) or 'images' with 'camera', "
          "'robot_poses' and 'pattern'");
  if (request.contains("poses")) {
    const json& p = request["poses"];
    Require(p.is_string() || p.is_object() || p.is_array(),
            "'poses' must be a file path or the pose JSON (object or array)");
    std::tie(h.poses_file, h.poses_text) = PathOrInline(request, "poses", "");
    for (const char* key : {"camera", "robot_poses", "pattern"})
      Require(!request.contains(key), std::string("'") + key + "' goes with 'images', not with 'poses'");
  } else {
    h.images = StringField(request, "images", kMaxPathText);
    Require(request.contains("camera") && request.contains("robot_poses"),
            "image input needs 'camera' (intrinsics, OpenCV YAML) and 'robot_poses' (JSON with T_base_flange)");
    h.camera = StringField(request, "camera", kMaxPathText);
    std::tie(h.robot_file, h.robot_text) = PathOrInline(request, "robot_poses", "");
    h.pattern = Pattern::Parse(StringField(request, "pattern", 200));
  }
  const Options o(request, "handeye", kHandEyeOptions, kHandEyeAliases);
  HandEyeOptions& he = h.options.handeye;
  const std::string method = o.Choice(
      "method", "refined", {"refined", "park", "tsai", "horaud", "andreff", "daniilidis", "shah", "li"});
  he.method = ParseHandEyeMethod(method);
  const std::string pairs = o.Choice("pairs", "all", {"all", "consecutive"});
  he.pairs = pairs == "all" ? PairMode::kAll : PairMode::kConsecutive;
  const std::string setup = o.Choice("setup", "eye-in-hand", {"eye-in-hand", "eye-to-hand"});
  he.setup = setup == "eye-in-hand" ? HandEyeSetup::kEyeInHand : HandEyeSetup::kEyeToHand;
  // The command line's default (apps/flexvi/calibrate_handeye.cc: --bootstrap 200).
  he.bootstrap_samples = static_cast<int>(o.Integer("bootstrap", 200, 0, 100000));
  he.seed = static_cast<uint64_t>(o.Integer("seed", 1, 0, INT64_MAX));
  he.allow_degenerate = o.Bool("allow_degenerate", false);
  const std::string outliers = o.Choice("outliers", "none", {"none", "precision"});
  h.options.outliers = outliers == "precision" ? HandEyeOutliers::kPrecision : HandEyeOutliers::kNone;
  h.options.Check();
  h.applied = {{"method", method},   {"pairs", pairs}, {"setup", setup}, {"bootstrap", he.bootstrap_samples},
               {"seed", he.seed},    {"allow_degenerate", he.allow_degenerate}, {"outliers", outliers}};
  if (!h.images.empty()) {
    h.applied["pattern"] = h.pattern.ToString();
    h.detector = ReadDetectorOptions(o, &h.applied);
  } else {
    for (const char* key : {"detector", "opencv_corners", "min_corners"})
      Require(!o.Has(key), std::string("option '") + key + "' is for image input ('images')");
  }
  return h;
}

// An input file as recorded (read through ReadFile: inside the roots, within its limit).
json InputJson(const std::string& path, const ReadLimit& limit = kImageFile) {
  const std::string bytes = ReadFile(path, limit);
  return {{"path", path}, {"fnv1a64", HexString(Fnv1a64(bytes.data(), bytes.size()))}, {"bytes", bytes.size()}};
}

json InlineInputJson(const std::string& what, const std::string& text) {
  return {{"path", "(inline " + what + ")"},
          {"fnv1a64", HexString(Fnv1a64(text.data(), text.size()))},
          {"bytes", text.size()}};
}

// The keys of a result JSON that hold its uncertainty (copied into the version's own field).
json UncertaintyOf(const json& result, const std::vector<std::string>& keys) {
  json out = json::object();
  for (const auto& k : keys)
    if (result.contains(k)) out[k] = result[k];
  return out;
}

void StopIfCancelled(const JobContext& context) {
  if (context.cancel && context.cancel->load()) throw Error("cancelled");
}

void Progress(const JobContext& context, const std::string& stage, size_t done, size_t total) {
  StopIfCancelled(context);
  if (context.progress) context.progress(stage, done, total);
}

ProgressFn ProgressOf(const JobContext& context) {
  return [&context](const std::string& stage, size_t done, size_t total) { Progress(context, stage, done, total); };
}

// Records a file input; ReadFile refuses it outside the roots (the job's ScopedReadRoots).
void FileInput(const ImageRoots& roots, const std::string& path, const std::string& what, const ReadLimit& limit,
               json* inputs) {
  roots.RequireInsideLexically(path, what);
  inputs->push_back(InputJson(path, limit));
}

CalibrationRecord NewRecord(const json& request, const std::string& kind, const json& inputs, const json& applied) {
  CalibrationRecord rec;
  rec.device = request["device"].get<std::string>();
  rec.kind = kind;
  rec.inputs_json = FiniteJsonText(inputs);
  rec.options_json = FiniteJsonText(applied);
  rec.tool_version = ToolVersion();
  return rec;
}

// The images of an image set, each inside the roots, recorded.
std::vector<std::string> ImageInputs(const ImageRoots& roots, const std::string& spec, json* inputs) {
  roots.RequireInsideLexically(spec, "images");
  const std::vector<std::string> files = ExpandImageSet(spec);
  for (const auto& f : files) inputs->push_back(InputJson(f));
  return files;
}

CalibrationRecord RunCamera(const json& request, const ImageRoots& roots, const JobContext& context) {
  CameraRequest c = ReadCameraRequest(request);
  ops::DetectionRequest& d = c.request.detection;
  d.threads = context.threads;
  d.cache = context.cache_dir;
  d.no_cache = context.cache_dir.empty();
  json inputs = json::array();
  const std::vector<std::string> files = ImageInputs(roots, c.request.images, &inputs);
  Progress(context, "detecting", 0, files.size());
  // Cancel and shutdown reach into the solve: its next iteration, its next resample.
  const std::function<bool()> cancelled = [cancel = context.cancel] { return cancel && cancel->load(); };
  const ProgressFn progress = [&context](const std::string& stage, size_t done, size_t total) {
    if (stage != "bootstrap") return Progress(context, stage, done, total);
    if (context.progress) context.progress(stage, done, total);  // cancelled through `cancelled`
  };
  const ops::CalibrateCameraResult result = ops::RunOnFiles(c.request, c.pattern, files, progress, cancelled);
  StopIfCancelled(context);
  // The result is the command line's JSON (`flexvi calibrate camera --json`): one
  // implementation, ops/calibrate_camera_json.h.
  const json result_json = ops::ToJson(result);
  CalibrationRecord rec = NewRecord(request, "camera", inputs, c.applied);
  rec.uncertainty_json =
      FiniteJsonText(UncertaintyOf(result_json, {"std_dev_method", "std_dev", "std_dev_covariance"}));
  rec.result_json = FiniteJsonText(result_json);
  rec.opencv_yaml = CameraCalibrationToOpenCVYaml(result.run.result, result.run.pattern);
  rec.ros_yaml = CameraToRosCameraInfoYaml(result.run.result.camera, rec.device);
  return rec;
}

CalibrationRecord RunStereo(const json& request, const ImageRoots& roots, const JobContext& context) {
  StereoRequest s = ReadStereoRequest(request);
  s.detector.cache_dir = context.cache_dir;
  s.detector.threads = context.threads;
  s.choices.threads = context.threads;
  json inputs = json::array();
  std::vector<std::string> unmatched;
  std::vector<std::pair<std::string, std::string>> files;
  if (!s.pairs.empty()) {
    for (const auto& [l, r] : s.pairs)
      for (const std::string* f : {&l, &r}) roots.RequireInsideLexically(*f, "image");
    files = s.pairs;
  } else {
    if (!s.pairs_file.empty()) {
      FileInput(roots, s.pairs_file, "pairs", kListFile, &inputs);
    } else {
      roots.RequireInsideLexically(s.left, "left");
      roots.RequireInsideLexically(s.right, "right");
    }
    files = StereoImagePairs(s.left, s.right, s.pairs_file, &unmatched);
  }
  for (const auto& [l, r] : files)
    for (const std::string* f : {&l, &r}) roots.RequireInsideLexically(*f, "image");
  for (const auto& [l, r] : files) {
    inputs.push_back(InputJson(l));
    inputs.push_back(InputJson(r));
  }
  std::optional<FixedStereoCameras> fixed;
  if (s.choices.fix_intrinsics) {
    FileInput(roots, s.left_camera, "left_camera", kCalibrationFile, &inputs);
    FileInput(roots, s.right_camera, "right_camera", kCalibrationFile, &inputs);
    fixed = FixedStereoCameras{ReadOpenCVCamera(s.left_camera), ReadOpenCVCamera(s.right_camera), s.left_camera,
                               s.right_camera};
  }
  Progress(context, "detecting", 0, 2 * files.size());
  StereoDetections d = DetectStereoPairs(files, s.pattern, s.detector, ProgressOf(context));
  d.unmatched = unmatched;
  Progress(context, "calibrating", 0, 1);
  const StereoCalibrationRun run =
      CalibrateStereoFromDetections(s.pattern, std::move(d), s.choices, fixed, ProgressOf(context));
  StopIfCancelled(context);
  // The command line's JSON (`flexvi calibrate stereo --json`, less the report's data).
  const json result = StereoCalibrationJson(run);
  CalibrationRecord rec = NewRecord(request, "stereo", inputs, s.applied);
  rec.uncertainty_json =
      FiniteJsonText(UncertaintyOf(result, {"std_dev_method", "std_dev", "std_dev_covariance"}));
  rec.result_json = FiniteJsonText(result);
  // The command line's files: -o, --ros-left, --ros-right (camera names left and right).
  rec.opencv_yaml = StereoToOpenCVYaml(run.result, run.rectification, s.pattern);
  bool metric = true;
  try {
    MetresPerUnit(s.pattern.unit);
  } catch (const Error&) {
    metric = false;  // ROS files are in metres: none for a unit that is not a length (export says so)
  }
  if (metric) {
    const StereoRig rig = run.Rig();
    rec.ros_yaml = StereoToRosCameraInfoYaml(rig, run.rectification, s.pattern.unit, true, "left");
    rec.ros_right_yaml = StereoToRosCameraInfoYaml(rig, run.rectification, s.pattern.unit, false, "right");
  }
  return rec;
}

CalibrationRecord RunHandEye(const json& request, const ImageRoots& roots, const JobContext& context) {
  HandEyeRequest h = ReadHandEyeRequest(request);
  json inputs = json::array();
  PoseSet poses;
  HandEyeImagePoses from_images;
  const bool images = !h.images.empty();
  if (!h.poses_file.empty()) {
    FileInput(roots, h.poses_file, "poses", kPoseFile, &inputs);
    poses = LoadPoseSet(h.poses_file);
  } else if (!h.poses_text.empty()) {
    inputs.push_back(InlineInputJson("poses", h.poses_text));
    poses = ParsePoseSetJson(h.poses_text, "the request's poses");
  } else {
    // As `flexvi calibrate handeye --images --camera --robot-poses` (its PosesFromImages).
    h.detector.cache_dir = context.cache_dir;
    h.detector.threads = context.threads;
    FileInput(roots, h.camera, "camera", kCalibrationFile, &inputs);
    const Camera camera = ReadOpenCVCamera(h.camera);
    std::string unit;
    std::vector<Rigid3> robot;
    if (!h.robot_file.empty()) {
      FileInput(roots, h.robot_file, "robot_poses", kPoseFile, &inputs);
      robot = LoadRobotPoses(h.robot_file, &unit);
    } else {
      inputs.push_back(InlineInputJson("robot_poses", h.robot_text));
      robot = ParseRobotPoses(h.robot_text, "the request's robot_poses", &unit);
    }
    const std::vector<std::string> files = ImageInputs(roots, h.images, &inputs);
    Progress(context, "detecting", 0, files.size());
    const auto detections = DetectImages(files, h.pattern, h.detector, ProgressOf(context));
    from_images = CameraPosesFromImages(camera, h.pattern, detections, robot, unit, h.images, h.camera);
    poses = from_images.poses;
  }
  Progress(context, "calibrating", 0, 1);
  const HandEyeCalibration c = RunHandEyeCalibration(poses, h.options, images ? &from_images : nullptr);
  StopIfCancelled(context);
  // The command line's JSON and YAML (`flexvi calibrate handeye --json`, its -o file).
  json result = HandEyeJson(c);
  if (images) {
    json left_out = json::array();
    for (const auto& f : from_images.left_out) left_out.push_back(f);
    result["images_left_out"] = left_out;
  }
  CalibrationRecord rec = NewRecord(request, "handeye", inputs, h.applied);
  rec.uncertainty_json = FiniteJsonText(UncertaintyOf(
      result, {"std_dev", "std_dev_method", "std_dev_covariance", "std_dev_covariance_method", "std_dev_frame"}));
  rec.result_json = FiniteJsonText(result);
  rec.opencv_yaml = HandEyeToYaml(c);
  return rec;
}

}  // namespace

std::vector<std::string> CalibrateRequestNotes(const json& request) {
  if (!request.is_object() || !request.contains("kind") || !request["kind"].is_string()) return {};
  const std::string kind = request["kind"].get<std::string>();
  if (kind == "camera") return Options(request, kind, kCameraOptions, kCameraAliases).notes();
  if (kind == "stereo") return Options(request, kind, kStereoOptions, kCameraAliases).notes();
  if (kind == "handeye") return Options(request, kind, kHandEyeOptions, kHandEyeAliases).notes();
  return {};
}

std::string ToolVersion() { return std::string("flexvi ") + FLEXVI_VERSION; }

ImageRoots ImageRoots::FromFolders(const std::vector<std::string>& folders) {
  ImageRoots out;
  for (const auto& f : folders) {
    std::error_code ec;
    const fs::path p = fs::canonical(f, ec);
    Require(!ec && fs::is_directory(p), "--image-root " + f + " is not an existing folder");
    out.roots.push_back(p.string());
  }
  return out;
}

void ImageRoots::RequireInsideLexically(const std::string& path, const std::string& what) const {
  RequireLexicallyInside(roots, path, what);
}

bool ImageRoots::ResolvesInside(const std::string& path) const {
  char* resolved = ::realpath(path.c_str(), nullptr);
  if (!resolved) return false;
  const std::string real = resolved;
  std::free(resolved);
  try {
    RequireLexicallyInside(roots, real, "path");  // the resolved path, judged as a request's
    return true;
  } catch (const Error&) {
    return false;
  }
}


void CheckCalibrateRequest(const json& request, const ImageRoots& roots) {
  const std::string kind = StringField(request, "kind", 20);
  const std::string device = StringField(request, "device", kMaxDeviceName);
  for (const unsigned char ch : device)
    Require(ch >= 0x20 && ch != 0x7f, "'device' must not hold control characters");
  if (request.contains("approve")) Require(request["approve"].is_boolean(), "'approve' must be true or false");
  if (kind == "camera") {
    const CameraRequest c = ReadCameraRequest(request);
    roots.RequireInsideLexically(c.request.images, "images");
  } else if (kind == "handeye") {
    const HandEyeRequest h = ReadHandEyeRequest(request);
    if (!h.poses_file.empty()) roots.RequireInsideLexically(h.poses_file, "poses");
    if (!h.images.empty()) {
      roots.RequireInsideLexically(h.images, "images");
      roots.RequireInsideLexically(h.camera, "camera");
      if (!h.robot_file.empty()) roots.RequireInsideLexically(h.robot_file, "robot_poses");
    }
  } else if (kind == "stereo") {
    const StereoRequest s = ReadStereoRequest(request);
    if (!s.left.empty()) {
      roots.RequireInsideLexically(s.left, "left");
      roots.RequireInsideLexically(s.right, "right");
    }
    if (!s.pairs_file.empty()) roots.RequireInsideLexically(s.pairs_file, "pairs");
    for (const auto& [l, r] : s.pairs) {
      roots.RequireInsideLexically(l, "image");
      roots.RequireInsideLexically(r, "image");
    }
    if (!s.left_camera.empty()) {
      roots.RequireInsideLexically(s.left_camera, "left_camera");
      roots.RequireInsideLexically(s.right_camera, "right_camera");
    }
  } else {
    throw Error("unknown kind '" + kind.substr(0, 20) + "': camera, stereo or handeye");
  }
}

CalibrationRecord RunCalibrationJob(const json& request, const ImageRoots& roots, const JobContext& context) {
  CheckCalibrateRequest(request, roots);
  // Every file the job opens, by whatever library function, is checked against the roots
  // on the file opened (core/files.h).
  const ScopedReadRoots scope(&roots.roots);
  const std::string kind = request["kind"].get<std::string>();
  if (kind == "camera") return RunCamera(request, roots, context);
  if (kind == "stereo") return RunStereo(request, roots, context);
  return RunHandEye(request, roots, context);
}

}  // namespace flexvi
