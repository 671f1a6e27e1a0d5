// flexvi capture: frames from GigE Vision / USB3 Vision cameras through Aravis
// (capture/camera_capture.h), written as PNG files with a sidecar JSON (docs/capture.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

#include "common.h"
#include "flexvi/capture/camera_capture.h"
#include "flexvi/capture/capture_files.h"
#include "flexvi/core/error.h"
#include "flexvi/core/output_set.h"

namespace flexvi::app {

namespace {

struct CaptureArgs {
  bool list = false;
  bool json = false;
  std::string camera;
  std::vector<std::string> stereo;
  std::string out_dir;
  double exposure_us = 0;  // 0: not given
  double gain_db = 0;
  bool gain_given = false;
  std::string clock = "host";
  StereoCaptureOptions options;
};

void List(const CaptureArgs& a) {
  const auto cameras = ListCameras();
  if (a.json) {
    std::fputs(CameraListJson(cameras).c_str(), stdout);
    return;
  }
  if (cameras.empty()) {
    std::printf("no camera found (check power, cables, the subnet, and that the firewall lets UDP port 3956 in)\n");
    return;
  }
  std::printf("%-36s %-16s %-16s %-16s %s\n", "id", "vendor", "model", "serial", "address");
  for (const auto& c : cameras)
    std::printf("%-36s %-16s %-16s %-16s %s\n", c.id.c_str(), c.vendor.c_str(), c.model.c_str(), c.serial.c_str(),
                c.address.c_str());
}

// A line when the camera took a value other than the one asked (its step or range).
void PrintSettings(const std::string& camera, const CameraSettings& s, const CaptureOptions& asked) {
  std::string line;
  auto add = [&](const char* what, const std::optional<double>& got, const std::optional<double>& want,
                 const char* unit) {
    if (!got) return;
    char text[160];
    if (want && std::abs(*want - *got) > 1e-9 * std::max(1.0, std::abs(*want)))
      std::snprintf(text, sizeof text, "%s %g %s (asked %g)", what, *got, unit, *want);
    else
      std::snprintf(text, sizeof text, "%s %g %s", what, *got, unit);
    line += (line.empty() ? "" : ", ") + std::string(text);
  };
  add("exposure", s.exposure_us, asked.exposure_us, "us");
  add("gain", s.gain_db, asked.gain_db, "dB");
  std::printf("%s: %s, %s %dx%d\n", camera.c_str(), line.c_str(), s.pixel_format.c_str(), s.width, s.height);
}

void Run(CaptureArgs a) {
  const int modes = (a.list ? 1 : 0) + (a.camera.empty() ? 0 : 1) + (a.stereo.empty() ? 0 : 1);
  Require(modes == 1, "give one of --list, --camera ID or --stereo ID1 ID2");
  if (a.list) {
    Require(a.out_dir.empty(), "--list writes nothing: leave --out out");
    return List(a);
  }
  Require(!a.json, "--json goes with --list");
  Require(!a.out_dir.empty(), "give --out DIR: the folder to write the frames into");
  if (a.exposure_us > 0) a.options.capture.exposure_us = a.exposure_us;
  if (a.gain_given) a.options.capture.gain_db = a.gain_db;
  a.options.clock = a.clock == "device" ? PairClock::kDevice : PairClock::kHost;
  a.options.Check();
  OutputSet outputs;
  outputs.AddFolder(a.out_dir);
  const auto progress = [](const std::string& stage, size_t done, size_t total) { Progress(stage, done, total); };
  if (!a.camera.empty()) {
    const CaptureResult r = CaptureFrames(a.camera, a.options.capture, progress);
    StageCapture(&outputs, a.out_dir, r);
    outputs.Commit();
    PrintSettings(r.camera.id, r.settings, a.options.capture);
    std::printf("captured %zu frames from %s into %s (capture.json)\n", r.frames.size(), r.camera.id.c_str(),
                a.out_dir.c_str());
    for (const auto& l : r.lost)
      std::fprintf(stderr, "warning: trigger %d triggered again: %s\n", l.trigger + 1, l.reason.c_str());
    return;
  }
  const StereoCaptureResult r = CaptureStereo(a.stereo[0], a.stereo[1], a.options, progress);
  StageStereoCapture(&outputs, a.out_dir, r, a.options.max_pair_dt_ms);
  outputs.Commit();
  PrintSettings(r.left_camera.id, r.left_settings, a.options.capture);
  PrintSettings(r.right_camera.id, r.right_settings, a.options.capture);
  std::printf("captured %zu stereo pairs from %s and %s into %s (pairs.txt, capture.json); %zu dropped\n",
              r.pairs.size(), r.left_camera.id.c_str(), r.right_camera.id.c_str(), a.out_dir.c_str(),
              r.dropped.size());
  for (const auto& d : r.dropped) std::printf("  dropped trigger %d: %s\n", d.trigger + 1, d.reason.c_str());
}

}  // namespace

void AddCapture(CLI::App* app) {
  auto args = std::make_shared<CaptureArgs>();
  auto* cmd = app->add_subcommand("capture", "grab frames from GigE Vision / USB3 Vision cameras (Aravis)");
  cmd->add_flag("--list", args->list, "list the cameras found");
  cmd->add_flag("--json", args->json, "with --list: JSON on stdout");
  cmd->add_option("--camera", args->camera, "id of the camera to capture from (see --list)");
  cmd->add_option("--stereo", args->stereo, "ids of the left and right cameras, triggered together")->expected(2);
  cmd->add_option("--count", args->options.capture.count, "frames (stereo: trigger rounds)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  cmd->add_option("--out", args->out_dir, "folder to write (created when the capture succeeded)");
  cmd->add_option("--exposure", args->exposure_us, "exposure time, microseconds (default: the camera's)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--gain", args->gain_db, "gain, dB (default: the camera's)")->each([args](const std::string&) {
    args->gain_given = true;
  });
  cmd->add_option("--interval", args->options.capture.interval_s, "seconds between triggers (time to move the board)")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  cmd->add_option("--pixel-format", args->options.capture.pixel_format,
                  "Mono8, BayerRG8, BayerGR8, BayerGB8, BayerBG8, RGB8 or BGR8 (default: the camera's)");
  cmd->add_option("--timeout", args->options.capture.timeout_ms, "ms to wait for a frame after its trigger")
      ->check(CLI::Range(1.0, 3.6e6))
      ->capture_default_str();
  cmd->add_option("--max-pair-dt", args->options.max_pair_dt_ms,
                  "stereo: drop pairs whose frames are farther apart, ms")
      ->check(CLI::Range(1e-3, 1e6))
      ->capture_default_str();
  cmd->add_option("--clock", args->clock,
                  "stereo: pair by host arrival times (host) or the cameras' clocks (device: PTP-synchronised cameras)")
      ->check(CLI::IsMember({"host", "device"}))
      ->capture_default_str();
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
