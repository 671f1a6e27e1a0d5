#include "flexvi/service/capture_job.h"

#include <cmath>
#include <filesystem>

#include "flexvi/capture/camera_capture.h"
#include "flexvi/capture/capture_files.h"
#include "flexvi/core/error.h"
#include "flexvi/core/output_set.h"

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
                key == "pixel_format",
            "unknown capture setting '" + key.substr(0, 40) +
                "': exposure_us, gain_db, interval_s, timeout_ms or pixel_format");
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

}  // namespace

json CalibrateRequestOfCapture(const json& request) {
  json c = {{"version", request.value("version", 1)},
            {"op", "calibrate"},
            {"kind", "camera"},
            {"device", request["device"]},
            {"pattern", request["pattern"]},
            {"images", Text(request, "out", 4096) + "/frame_*.png"}};
  if (request.contains("options")) c["options"] = request["options"];
  if (request.contains("approve")) c["approve"] = request["approve"];
  return c;
}

void CheckCaptureRequest(const json& request, const ImageRoots& roots) {
  Text(request, "device", 200);
  Text(request, "camera", 200);
  Text(request, "pattern", 200);
  const std::string out = Text(request, "out", 4096);
  Require(fs::path(out).is_absolute(), "'out' must be an absolute folder path on the server");
  Require(out.find_first_of("*?[") == std::string::npos, "'out' must be a folder, not a pattern");
  roots.RequireInsideLexically(out, "out");
  const fs::path parent = fs::path(out).lexically_normal().parent_path();
  std::error_code ec;
  Require(fs::is_directory(parent, ec), "the parent folder of 'out' does not exist on the server");
  ReadCaptureOptions(request);
  CheckCalibrateRequest(CalibrateRequestOfCapture(request), roots);
}

CalibrationRecord RunCaptureJob(const json& request, const ImageRoots& roots, const JobContext& context) {
  const CaptureOptions options = ReadCaptureOptions(request);
  const std::string out = fs::path(request["out"].get<std::string>()).lexically_normal().string();
  roots.RequireInsideLexically(out, "out");
  const CaptureResult captured =
      CaptureFrames(request["camera"].get<std::string>(), options, [&](const std::string& stage, size_t d, size_t t) {
        if (context.cancel && context.cancel->load()) throw Error("cancelled");
        if (context.progress) context.progress(stage, d, t);
      });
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
  applied["capture"] = settings;
  record.options_json = applied.dump();
  return record;
}

}  // namespace flexvi
