#include "flexvi/service/capture_job.h"

#include <cmath>
#include <filesystem>

#include "flexvi/capture/camera_capture.h"
#include "flexvi/capture/capture_files.h"
#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/output_set.h"
#include "flexvi/core/text.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace flexvi {

namespace {

std::string Text(const json& request, const std::string& key, size_t max_size) {
  Require(request.contains(key), "'" + key + "' is missing");
  Require(request[key].is_string(), "'" + key + "' must be a string");
  const std::string v = request[key].get<std::string>();
  Require(!v.empty() && v.size() <= max_size,
          "'" + key + "' must be a string of 1 to " + std::to_string(max_size) + " characters");
  return v;
}

// The request's "capture" object as CaptureOptions (count from "count").
CaptureOptions ReadCaptureOptions(const json& request) {
  CaptureOptions o;
  Require(request.contains("count") && request["count"].is_number_integer(),
          "'count' is missing or not an integer: the number of views to capture");
  const int64_t count = request["count"].get<int64_t>();
  Require(count >= 1 && count <= 1000, "'count' must be in [1, 1000]");
  o.count = static_cast<int>(count);
  if (!request.contains("capture")) return o;
  const json& c = request["capture"];
  Require(c.is_object(), "'capture' must be an object (exposure_us, gain_db, interval_s, timeout_ms, pixel_format)");
  auto number = [&](const std::string& key) -> std::optional<double> {
    if (!c.contains(key)) return std::nullopt;
    Require(c[key].is_number() && std::isfinite(c[key].get<double>()), "capture '" + key + "' must be a number");
    return c[key].get<double>();
  };
  for (const auto& [key, value] : c.items()) {
    (void)value;
    Require(key == "exposure_us" || key == "gain_db" || key == "interval_s" || key == "timeout_ms" ||
                key == "pixel_format" || (key == "max_pair_dt_ms" && request.contains("stereo")),
            "unknown capture setting '" + key.substr(0, 40) +
                "': exposure_us, gain_db, interval_s, timeout_ms, pixel_format (and max_pair_dt_ms with 'stereo')");
  }
  o.exposure_us = number("exposure_us");
  o.gain_db = number("gain_db");
  if (const auto v = number("interval_s")) o.interval_s = *v;
  if (const auto v = number("timeout_ms")) o.timeout_ms = *v;
  if (c.contains("pixel_format")) {
    Require(c["pixel_format"].is_string(), "capture 'pixel_format' must be a string");
    o.pixel_format = c["pixel_format"].get<std::string>();
  }
  o.Check();
  return o;
}

bool IsStereo(const json& request) { return request.contains("stereo"); }

// The request's "stereo" cameras [left, right] and its capture settings.
StereoCaptureOptions ReadStereoCaptureOptions(const json& request) {
  StereoCaptureOptions s;
  s.capture = ReadCaptureOptions(request);
  if (request.contains("capture") && request["capture"].contains("max_pair_dt_ms")) {
    const json& v = request["capture"]["max_pair_dt_ms"];
    Require(v.is_number() && std::isfinite(v.get<double>()), "capture 'max_pair_dt_ms' must be a number");
    s.max_pair_dt_ms = v.get<double>();
  }
  s.Check();
  return s;
}

std::pair<std::string, std::string> StereoCameras(const json& request) {
  const json& c = request["stereo"];
  Require(c.is_array() && c.size() == 2 && c[0].is_string() && c[1].is_string(),
          "'stereo' must be [left, right], two camera ids (flexvi capture --list)");
  const std::string l = c[0].get<std::string>(), r = c[1].get<std::string>();
  Require(!l.empty() && !r.empty() && l.size() <= 200 && r.size() <= 200,
          "the camera ids of 'stereo' must have 1 to 200 characters");
  return {l, r};
}

}  // namespace

json CalibrateRequestOfCapture(const json& request) {
  json c = {{"version", request.value("version", 1)},
            {"op", "calibrate"},
            {"kind", IsStereo(request) ? "stereo" : "camera"},
            {"device", request["device"]},
            {"pattern", request["pattern"]}};
  // The folder's frames: a camera's frame_*.png, a rig's pairs list (StageStereoCapture).
  if (IsStereo(request)) c["pairs"] = Text(request, "out", 4096) + "/pairs.txt";
  else c["images"] = Text(request, "out", 4096) + "/frame_*.png";
  if (request.contains("options")) c["options"] = request["options"];
  if (request.contains("approve")) c["approve"] = request["approve"];
  return c;
}

void CheckCaptureRequest(const json& request, const ImageRoots& roots) {
  Text(request, "device", 200);
  if (IsStereo(request)) {
    Require(!request.contains("camera"), "give 'camera' (one camera) or 'stereo' ([left, right]), not both");
    StereoCameras(request);
    ReadStereoCaptureOptions(request);
  } else {
    Text(request, "camera", 200);
  }
  Text(request, "pattern", 200);
  const std::string out = Text(request, "out", 4096);
  Require(fs::path(out).is_absolute(), "'out' must be an absolute folder path on the server");
  Require(out.find_first_of("*?[") == std::string::npos, "'out' must be a folder, not a pattern");
  roots.RequireInsideLexically(out, "out");
  const fs::path parent = fs::path(out).lexically_normal().parent_path();
  std::error_code ec;
  // Judged resolved first: one message for a folder that is missing and one that lies
  // outside the roots (through a link), so that nothing outside them is told.
  Require(roots.ResolvesInside(parent.string()) && fs::is_directory(parent, ec),
          "the parent folder of 'out' does not exist inside the service's image roots "
          "(--image-root), links "
          "resolved: give a folder inside them");
  ReadCaptureOptions(request);
  CheckCalibrateRequest(CalibrateRequestOfCapture(request), roots);
}

CalibrationRecord RunCaptureJob(const json& request, const ImageRoots& roots, const JobContext& context) {
  const std::string out = fs::path(request["out"].get<std::string>()).lexically_normal().string();
  roots.RequireInsideLexically(out, "out");
  // Written where it resolves to: a linked folder inside a root must not lead the frames out.
  const std::string parent = fs::path(out).parent_path().string();
  Require(roots.ResolvesInside(parent) && (!fs::exists(out) || roots.ResolvesInside(out)),
          "'out' " + Quote(out) + " does not lie inside the service's image roots (--image-root) once links are "
          "resolved: give a folder inside them");
  const auto progress = [&](const std::string& stage, size_t d, size_t t) {
    if (context.cancel && context.cancel->load()) throw Error("cancelled");
    if (context.progress) context.progress(stage, d, t);
  };
  if (IsStereo(request)) {
    // Both cameras triggered together, frames paired by timestamp, then the rig calibrated
    // on the pairs list (kind stereo), one job.
    const StereoCaptureOptions options = ReadStereoCaptureOptions(request);
    const auto [left_id, right_id] = StereoCameras(request);
    const StereoCaptureResult captured = CaptureStereo(left_id, right_id, options, progress);
    {
      OutputSet outputs;
      outputs.AddFolder(out);
      StageStereoCapture(&outputs, out, captured, options.max_pair_dt_ms);
      outputs.Commit();
    }
    CalibrationRecord record = RunCalibrationJob(CalibrateRequestOfCapture(request), roots, context);
    json applied = json::parse(record.options_json.empty() ? "{}" : record.options_json, nullptr, false);
    if (!applied.is_object()) applied = json::object();
    json settings = {{"stereo", {captured.left_camera.id, captured.right_camera.id}},
                     {"count", options.capture.count},
                     {"out", out},
                     {"pairs", captured.pairs.size()},
                     {"pairs_dropped", captured.dropped.size()},
                     {"max_pair_dt_ms", options.max_pair_dt_ms},
                     {"clock", captured.clock},
                     {"pixel_format", captured.left_settings.pixel_format}};
    if (captured.left_settings.exposure_us) settings["exposure_us"] = *captured.left_settings.exposure_us;
    if (captured.left_settings.gain_db) settings["gain_db"] = *captured.left_settings.gain_db;
    applied["capture"] = settings;
    record.options_json = applied.dump();
    return record;
  }
  const CaptureOptions options = ReadCaptureOptions(request);
  const CaptureResult captured = CaptureFrames(request["camera"].get<std::string>(), options, progress);
  {
    OutputSet outputs;
    outputs.AddFolder(out);
    StageCapture(&outputs, out, captured);
    outputs.Commit();
  }
  CalibrationRecord record = RunCalibrationJob(CalibrateRequestOfCapture(request), roots, context);
  // The record's options say how the views were taken.
  json applied = json::parse(record.options_json.empty() ? "{}" : record.options_json, nullptr, false);
  if (!applied.is_object()) applied = json::object();
  json settings = {{"camera", captured.camera.id}, {"count", options.count}, {"out", out},
                   {"pixel_format", captured.settings.pixel_format}};
  if (captured.settings.exposure_us) settings["exposure_us"] = *captured.settings.exposure_us;
  if (captured.settings.gain_db) settings["gain_db"] = *captured.settings.gain_db;
  settings["frames_lost"] = captured.lost.size();  // incomplete frames triggered again (capture.json lists them)
  applied["capture"] = settings;
  record.options_json = applied.dump();
  return record;
}

}  // namespace flexvi
