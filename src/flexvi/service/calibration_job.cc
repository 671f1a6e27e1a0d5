#include "flexvi/service/calibration_job.h"

#include <filesystem>
#include <map>
#include <set>

#include "flexvi/calib/mono_calibration.h"
#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/finite_check.h"
#include "flexvi/handeye/calibrate_handeye.h"
#include "flexvi/handeye/pose_set.h"
#include "flexvi/io/camera_yaml.h"
#include "flexvi/pipeline/camera_pipeline.h"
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

// The request's "options" object, read with types checked and unknown names refused.
class Options {
 public:
  Options(const json& request, const std::string& kind, const std::set<std::string>& known) {
    if (!request.contains("options")) return;
    const json& o = request.at("options");
    Require(o.is_object(), "'options' must be an object");
    for (const auto& [key, value] : o.items()) {
      Require(known.count(key) > 0, "unknown option '" + key + "' for kind " + kind);
      (void)value;
    }
    options_ = o;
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
};

const std::set<std::string> kCameraOptions = {
    "rational",      "fix_principal_point", "fix_aspect_ratio", "zero_tangential", "fix_k3",
    "opencv_compatible", "no_board_warp",   "outlier_sigmas",   "std_dev_method",  "bootstrap_samples",
    "seed",          "detector",            "opencv_corners"};
const std::set<std::string> kHandEyeOptions = {"method", "pairs", "setup", "bootstrap", "seed", "allow_degenerate"};

std::string StringField(const json& request, const std::string& key, size_t max_size) {
  Require(request.contains(key), "'" + key + "' is missing");
  Require(request[key].is_string(), "'" + key + "' must be a string");
  const std::string v = request[key].get<std::string>();
  Require(!v.empty(), "'" + key + "' is empty");
  Require(v.size() <= max_size, "'" + key + "' is longer than " + std::to_string(max_size) + " characters");
  return v;
}

bool InsideOf(const fs::path& p, const fs::path& root) {
  const fs::path rel = p.lexically_relative(root);
  return !rel.empty() && *rel.begin() != "..";
}

// The part of an image-set specification before its first wildcard.
std::string BeforeWildcards(const std::string& spec) {
  const size_t w = spec.find_first_of("*?[");
  if (w == std::string::npos) return spec;
  const size_t slash = spec.rfind('/', w);
  return slash == std::string::npos ? std::string() : spec.substr(0, slash + 1);
}

// The camera request as the solver's options (the same settings as `flexvi calibrate camera`).
struct CameraRequest {
  Pattern pattern;
  std::string images;
  MonoCalibrationOptions mono;
  DetectorOptions detector;
  json applied;  // the options as applied, for the record
};

CameraRequest ReadCameraRequest(const json& request) {
  CameraRequest c;
  c.images = StringField(request, "images", kMaxPathText);
  c.pattern = Pattern::Parse(StringField(request, "pattern", 200));
  const Options o(request, "camera", kCameraOptions);
  // The request's options as the command line's flags, mapped as the command line maps them.
  CameraCalibrationChoices s;
  s.opencv_compatible = o.Bool("opencv_compatible", false);
  s.outlier_sigmas = o.Number("outlier_sigmas", s.outlier_sigmas, 0, 1e6);
  s.no_board_warp = o.Bool("no_board_warp", false);
  s.rational = o.Bool("rational", false);
  s.fix_principal_point = o.Bool("fix_principal_point", false);
  s.fix_aspect_ratio = o.Bool("fix_aspect_ratio", false);
  s.zero_tangential = o.Bool("zero_tangential", false);
  s.fix_k3 = o.Bool("fix_k3", false);
  s.std_dev_method = o.Choice("std_dev_method", "bootstrap", {"bootstrap", "covariance"});
  s.bootstrap_samples = static_cast<int>(o.Integer("bootstrap_samples", s.bootstrap_samples, 2, 100000));
  s.seed = static_cast<uint64_t>(o.Integer("seed", 1, 0, INT64_MAX));
  c.mono = s.ToOptions();
  const bool opencv_compatible = s.opencv_compatible;
  const std::string method = s.std_dev_method;
  const std::string detector = o.Choice("detector", "classic", {"classic", "sector"});
  c.detector.sector_based = detector == "sector";
  const bool opencv_corners = o.Bool("opencv_corners", false);
  if (opencv_corners) {
    c.detector.symmetric_refinement = false;
    c.detector.subpix_blur_sigma_px = 0;
  }
  c.applied = {{"pattern", c.pattern.ToString()},
               {"opencv_compatible", opencv_compatible},
               {"rational", c.mono.model == DistortionModel::kRational8},
               {"fix_principal_point", c.mono.fix_principal_point},
               {"fix_aspect_ratio", c.mono.fix_aspect_ratio},
               {"zero_tangential", c.mono.zero_tangential},
               {"fix_k3", c.mono.fix_k3},
               {"board_warp", c.mono.estimate_board_warp},
               {"outlier_sigmas", c.mono.outlier_sigmas},
               {"std_dev_method", method},
               {"bootstrap_samples", c.mono.std_dev_options.bootstrap_samples},
               {"seed", c.mono.std_dev_options.seed},
               {"detector", detector},
               {"opencv_corners", opencv_corners}};
  return c;
}

struct HandEyeRequest {
  std::string poses_file;   // or
  std::string poses_text;   // inline pose JSON
  HandEyeOptions options;
  json applied;
};

HandEyeRequest ReadHandEyeRequest(const json& request) {
  HandEyeRequest h;
  Require(request.contains("poses"), "'poses' is missing: a pose file's path, or the pose JSON itself");
  const json& p = request["poses"];
  if (p.is_string()) {
    h.poses_file = StringField(request, "poses", kMaxPathText);
  } else {
    Require(p.is_object() || p.is_array(), "'poses' must be a file path or the pose JSON (object or array)");
    h.poses_text = p.dump();
  }
  Require(!request.contains("images"),
          "hand-eye from images is not served yet: give the poses (T_base_flange with T_camera_target)");
  const Options o(request, "handeye", kHandEyeOptions);
  const std::string method = o.Choice(
      "method", "refined", {"refined", "park", "tsai", "horaud", "andreff", "daniilidis", "shah", "li"});
  h.options.method = ParseHandEyeMethod(method);
  const std::string pairs = o.Choice("pairs", "all", {"all", "consecutive"});
  h.options.pairs = pairs == "all" ? PairMode::kAll : PairMode::kConsecutive;
  const std::string setup = o.Choice("setup", "eye-in-hand", {"eye-in-hand", "eye-to-hand"});
  h.options.setup = setup == "eye-in-hand" ? HandEyeSetup::kEyeInHand : HandEyeSetup::kEyeToHand;
  h.options.bootstrap_samples = static_cast<int>(o.Integer("bootstrap", h.options.bootstrap_samples, 0, 100000));
  h.options.seed = static_cast<uint64_t>(o.Integer("seed", 1, 0, INT64_MAX));
  h.options.allow_degenerate = o.Bool("allow_degenerate", false);
  h.options.Check();
  h.applied = {{"method", method}, {"pairs", pairs}, {"setup", setup}, {"bootstrap", h.options.bootstrap_samples},
               {"seed", h.options.seed}, {"allow_degenerate", h.options.allow_degenerate}};
  return h;
}

json InputJson(const std::string& path) {
  const std::string bytes = ReadFile(path);
  return {{"path", path}, {"fnv1a64", HexString(Fnv1a64(bytes.data(), bytes.size()))}, {"bytes", bytes.size()}};
}

json StdDevJson(const std::array<double, kNumIntrinsics>& value, const std::array<StdDevStatus, kNumIntrinsics>& status,
                int count) {
  json out = json::object();
  for (int i = 0; i < count; ++i)
    out[IntrinsicNames()[i]] = status[i] == StdDevStatus::kEstimated ? json(value[i]) : json(StdDevStatusName(status[i]));
  return out;
}

json Vector3Json(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

json HandEyeStdDevJson(const HandEyeStdDev& sd) {
  if (!sd.available) return {{"available", false}, {"reason", sd.reason}};
  return {{"available", true}, {"method", sd.method}, {"rotation_deg", Vector3Json(sd.rotation_deg)},
          {"translation", Vector3Json(sd.translation)}};
}

void StopIfCancelled(const JobContext& context) {
  if (context.cancel && context.cancel->load()) throw Error("cancelled");
}

void Progress(const JobContext& context, const std::string& stage, size_t done, size_t total) {
  StopIfCancelled(context);
  if (context.progress) context.progress(stage, done, total);
}

CalibrationRecord RunCamera(const json& request, const ImageRoots& roots, const JobContext& context) {
  CameraRequest c = ReadCameraRequest(request);
  c.detector.cache_dir = context.cache_dir;
  c.detector.threads = context.threads;
  c.mono.std_dev_options.threads = context.threads;
  // Cancel and shutdown reach into the solve: its next iteration, its next resample.
  if (context.cancel) c.mono.interrupted = [cancel = context.cancel] { return cancel->load(); };
  c.mono.std_dev_options.progress = [&context](size_t done, size_t total) {
    if (context.progress) context.progress("bootstrap", done, total);
  };
  roots.RequireInsideLexically(c.images, "images");
  const std::vector<std::string> files = ExpandImageSet(c.images);
  for (const auto& f : files) roots.RequireInside(f, "image");
  json inputs = json::array();
  for (const auto& f : files) inputs.push_back(InputJson(f));
  Progress(context, "detecting", 0, files.size());
  const auto detections = DetectImageSet(files, c.pattern, c.detector, [&](size_t done, size_t total) {
    Progress(context, "detecting", done, total);
  });
  size_t found = 0;
  for (const auto& d : detections) found += d.found;
  Require(found > 0, "the pattern " + c.pattern.ToString() + " was found in none of the " +
                         std::to_string(files.size()) +
                         " images: check the pattern (inner corners, e.g. 9x7 for a 10x8-square board)");
  std::vector<std::pair<std::string, std::string>> skipped;
  const auto views = ViewsFromDetections(c.pattern, detections, &skipped);
  Progress(context, "calibrating", 0, 1);
  const MonoCalibrationResult r = CalibrateCamera(views, detections.front().width, detections.front().height, c.mono);
  StopIfCancelled(context);
  const int n = 4 + NumDistortionCoefficients(r.camera.model());
  CalibrationRecord rec;
  rec.device = request["device"].get<std::string>();
  rec.kind = "camera";
  rec.inputs_json = FiniteJsonText(inputs);
  rec.options_json = FiniteJsonText(c.applied);
  rec.tool_version = ToolVersion();
  rec.uncertainty_json = FiniteJsonText(
      json{{"std_dev_method", r.std_dev_method},
           {"std_dev", StdDevJson(r.std_dev, r.std_dev_status, n)},
           {"std_dev_covariance", StdDevJson(r.std_dev_covariance, r.std_dev_covariance_status, n)}});
  json skipped_json = json::array();
  for (const auto& [file, reason] : skipped) skipped_json.push_back({{"file", file}, {"reason", reason}});
  json camera = {{"width", r.camera.width()}, {"height", r.camera.height()},
                 {"model", DistortionModelName(r.camera.model())}};
  for (int i = 0; i < n; ++i) camera[IntrinsicNames()[i]] = r.camera.params()[i];
  camera["distortion"] = r.camera.Distortion();
  json result = {{"camera", camera},
                 {"unit", c.pattern.unit},
                 {"rms_px", r.rms_px},
                 {"points_used", r.points_used},
                 {"views", r.views.size()},
                 {"corners_rejected", r.rejected_points.size()},
                 {"images_without_target", skipped_json},
                 {"converged", r.converged},
                 {"warnings", r.warnings}};
  if (r.board_warp_estimated) result["board_warp"] = json::array({r.board_warp.x(), r.board_warp.y()});
  rec.result_json = FiniteJsonText(result);
  rec.opencv_yaml = CameraCalibrationToOpenCVYaml(r, c.pattern);
  rec.ros_yaml = CameraToRosCameraInfoYaml(r.camera, rec.device);
  return rec;
}

CalibrationRecord RunHandEye(const json& request, const ImageRoots& roots, const JobContext& context) {
  const HandEyeRequest h = ReadHandEyeRequest(request);
  json inputs = json::array();
  PoseSet poses;
  if (!h.poses_file.empty()) {
    roots.RequireInsideLexically(h.poses_file, "poses");
    roots.RequireInside(h.poses_file, "poses");
    inputs.push_back(InputJson(h.poses_file));
    poses = LoadPoseSet(h.poses_file);
  } else {
    inputs.push_back({{"path", "(inline)"},
                      {"fnv1a64", HexString(Fnv1a64(h.poses_text.data(), h.poses_text.size()))},
                      {"bytes", h.poses_text.size()}});
    poses = ParsePoseSetJson(h.poses_text, "the request's poses");
  }
  Progress(context, "calibrating", 0, 1);
  const HandEyeResult r = CalibrateHandEye(poses, h.options);
  StopIfCancelled(context);
  CalibrationRecord rec;
  rec.device = request["device"].get<std::string>();
  rec.kind = "handeye";
  rec.inputs_json = FiniteJsonText(inputs);
  rec.options_json = FiniteJsonText(h.applied);
  rec.tool_version = ToolVersion();
  rec.uncertainty_json = FiniteJsonText(json{{"std_dev", HandEyeStdDevJson(r.std_dev)},
                                             {"std_dev_covariance", HandEyeStdDevJson(r.std_dev_covariance)}});
  const Eigen::Matrix4d m = r.X.Matrix();
  json matrix = json::array();
  for (int i = 0; i < 4; ++i) matrix.push_back(json::array({m(i, 0), m(i, 1), m(i, 2), m(i, 3)}));
  const Eigen::Vector4d q = r.X.QuaternionXyzw();
  json result = {{"name", r.x_name},
                 {"unit", r.unit},
                 {"matrix", matrix},
                 {"translation", Vector3Json(r.X.translation())},
                 {"quaternion_xyzw", json::array({q[0], q[1], q[2], q[3]})},
                 {"poses", poses.T_base_flange.size()},
                 {"translation_variance_sum", r.translation_variance_sum},
                 {"rotation_spread_deg", r.rotation_spread_deg},
                 {"converged", r.converged},
                 {"warnings", r.warnings},
                 {"notes", r.notes}};
  rec.result_json = FiniteJsonText(result);
  return rec;
}

}  // namespace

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
  Require(!roots.empty(), "the service was started without --image-root: it reads no files");
  Require(!path.empty() && path[0] == '/', what + " must be given as an absolute path on the server");
  const fs::path p = fs::path(BeforeWildcards(path)).lexically_normal();
  for (const auto& r : roots)
    if (InsideOf(p, r)) return;
  throw Error(what + " " + path.substr(0, 200) + " is outside the service's image roots (--image-root)");
}

void ImageRoots::RequireInside(const std::string& path, const std::string& what) const {
  Require(!roots.empty(), "the service was started without --image-root: it reads no files");
  std::error_code ec;
  const fs::path p = fs::canonical(path, ec);
  Require(!ec, what + " " + path.substr(0, 200) + " cannot be resolved (" + ec.message() + ")");
  for (const auto& r : roots)
    if (InsideOf(p, r)) return;
  throw Error(what + " " + path.substr(0, 200) + " resolves to " + p.string().substr(0, 200) +
              ", outside the service's image roots (--image-root)");
}

void CheckCalibrateRequest(const json& request, const ImageRoots& roots) {
  const std::string kind = StringField(request, "kind", 20);
  const std::string device = StringField(request, "device", kMaxDeviceName);
  for (const unsigned char ch : device)
    Require(ch >= 0x20 && ch != 0x7f, "'device' must not hold control characters");
  if (request.contains("approve")) Require(request["approve"].is_boolean(), "'approve' must be true or false");
  if (kind == "camera") {
    const CameraRequest c = ReadCameraRequest(request);
    roots.RequireInsideLexically(c.images, "images");
  } else if (kind == "handeye") {
    const HandEyeRequest h = ReadHandEyeRequest(request);
    if (!h.poses_file.empty()) roots.RequireInsideLexically(h.poses_file, "poses");
  } else if (kind == "stereo") {
    throw Error("kind stereo is not served yet (its pipeline still lives in the command line): "
                "run flexvi calibrate stereo");
  } else {
    throw Error("unknown kind '" + kind.substr(0, 20) + "': camera, stereo or handeye");
  }
}

CalibrationRecord RunCalibrationJob(const json& request, const ImageRoots& roots, const JobContext& context) {
  CheckCalibrateRequest(request, roots);
  const std::string kind = request["kind"].get<std::string>();
  if (kind == "camera") return RunCamera(request, roots, context);
  return RunHandEye(request, roots, context);
}

}  // namespace flexvi
