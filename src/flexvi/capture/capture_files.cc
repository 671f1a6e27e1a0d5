#include "flexvi/capture/capture_files.h"

#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "flexvi/core/error.h"
#include "flexvi/image/image_codec.h"

namespace flexvi {

namespace {

using nlohmann::json;

json CameraJson(const CameraInfo& c) {
  return {{"id", c.id},           {"vendor", c.vendor},   {"model", c.model},
          {"serial", c.serial},   {"address", c.address}, {"protocol", c.protocol}};
}

json SettingsJson(const CameraSettings& s) {
  json j;
  // A control the camera lacks is a status text, never a number.
  if (s.exposure_us) j["exposure_us"] = *s.exposure_us;
  else j["exposure_us"] = "not available on this camera";
  if (s.gain_db) j["gain_db"] = *s.gain_db;
  else j["gain_db"] = "not available on this camera";
  j["pixel_format"] = s.pixel_format;
  j["width"] = s.width;
  j["height"] = s.height;
  return j;
}

json FrameJson(const Frame& f) {
  return {{"trigger", f.trigger},
          {"frame_id", f.frame_id},
          {"device_timestamp_ns", f.device_timestamp_ns},
          {"host_timestamp_ns", f.host_timestamp_ns},
          {"pixel_format", f.pixel_format}};
}

std::string Numbered(const std::string& prefix, int n) {
  char name[64];
  std::snprintf(name, sizeof name, "%s_%03d.png", prefix.c_str(), n);
  return name;
}

std::string Png(const cv::Mat& image) {
  std::vector<uchar> png;
  Require(EncodeImage(".png", image, &png), "could not encode a frame as PNG");
  return std::string(png.begin(), png.end());
}

std::string Absolute(const std::string& path) {
  return std::filesystem::absolute(std::filesystem::path(path)).lexically_normal().string();
}

}  // namespace

std::string CameraListJson(const std::vector<CameraInfo>& cameras) {
  json j = json::array();
  for (const auto& c : cameras) j.push_back(CameraJson(c));
  return j.dump(2) + "\n";
}

std::vector<std::string> StageCapture(OutputSet* outputs, const std::string& folder, const CaptureResult& capture) {
  json frames = json::array();
  std::vector<std::string> files;
  for (const Frame& f : capture.frames) {
    const std::string name = Numbered("frame", f.trigger);
    outputs->Write(folder + "/" + name, Png(f.image));
    json j = FrameJson(f);
    j["file"] = name;
    frames.push_back(j);
    files.push_back(folder + "/" + name);
  }
  const json sidecar = {{"capture_kind", "camera"},
                        {"camera", CameraJson(capture.camera)},
                        {"settings", SettingsJson(capture.settings)},
                        {"timestamps", "device: the camera's clock (ns, its own epoch); host: arrival at this host "
                                       "(ns since 1970, CLOCK_REALTIME)"},
                        {"frames", frames}};
  json lost = json::array();
  for (const LostFrame& l : capture.lost) {
    json j = {{"trigger", l.trigger}, {"reason", l.reason}};
    if (l.frame_id) j["frame_id"] = l.frame_id;
    lost.push_back(j);
  }
  json with_lost = sidecar;
  with_lost["lost_frames"] = lost;  // incomplete frames, each triggered again
  outputs->Write(folder + "/capture.json", with_lost.dump(2) + "\n");
  return files;
}

std::vector<std::pair<std::string, std::string>> StageStereoCapture(OutputSet* outputs, const std::string& folder,
                                                                    const StereoCaptureResult& capture,
                                                                    double max_pair_dt_ms) {
  json pairs = json::array(), dropped = json::array();
  std::vector<std::pair<std::string, std::string>> files;
  std::string list = "# left,right: the pairs of `flexvi capture --stereo` (calibrate stereo --pairs)\n";
  for (const StereoFramePair& p : capture.pairs) {
    const std::string l = Numbered("left", p.left.trigger), r = Numbered("right", p.left.trigger);
    outputs->Write(folder + "/" + l, Png(p.left.image));
    outputs->Write(folder + "/" + r, Png(p.right.image));
    json j = {{"left", l}, {"right", r}, {"dt_ms", p.dt_ms}, {"left_frame", FrameJson(p.left)},
              {"right_frame", FrameJson(p.right)}};
    pairs.push_back(j);
    files.emplace_back(folder + "/" + l, folder + "/" + r);
    list += Absolute(folder + "/" + l) + "," + Absolute(folder + "/" + r) + "\n";
  }
  for (const DroppedStereoFrame& d : capture.dropped) {
    json j = {{"trigger", d.trigger}, {"reason", d.reason}};
    if (d.left) j["left_frame"] = FrameJson(*d.left);
    if (d.right) j["right_frame"] = FrameJson(*d.right);
    if (d.left && d.right) j["dt_ms"] = d.dt_ms;
    dropped.push_back(j);
  }
  const json sidecar = {{"capture_kind", "stereo"},
                        {"left_camera", CameraJson(capture.left_camera)},
                        {"right_camera", CameraJson(capture.right_camera)},
                        {"left_settings", SettingsJson(capture.left_settings)},
                        {"right_settings", SettingsJson(capture.right_settings)},
                        {"clock", capture.clock},
                        {"max_pair_dt_ms", max_pair_dt_ms},
                        {"dt", "left minus right on the clock named, ms"},
                        {"pairs", pairs},
                        {"dropped", dropped}};
  outputs->Write(folder + "/pairs.txt", list);
  outputs->Write(folder + "/capture.json", sidecar.dump(2) + "\n");
  return files;
}

}  // namespace flexvi
