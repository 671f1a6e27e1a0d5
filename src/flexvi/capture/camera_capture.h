// Frame acquisition from GigE Vision and USB3 Vision cameras through Aravis (the GenICam
// library such rigs use): list the cameras, open one by id, set exposure and gain, and
// grab frames by software trigger, with the camera's frame ids and both timestamps (the
// camera's clock and the host's arrival time). A stereo capture triggers two cameras
// together and pairs their frames by timestamp (frame_pairing.h), dropping pairs that
// were not simultaneous. Aravis stays inside the .cc: no header of flexvi names it.
// The library prints nothing: progress goes to a callback, failures are flexvi::Error.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "flexvi/capture/frame_pairing.h"
#include "flexvi/core/progress.h"

namespace flexvi {

struct CameraInfo {
  std::string id;        // what OpenCamera takes ("Aravis-Fake-GV01", "Allied Vision-...-02-2142A")
  std::string vendor;
  std::string model;
  std::string serial;
  std::string address;   // IP address (GigE Vision) or bus address (USB3 Vision)
  std::string protocol;  // "GigEVision", "USB3Vision", ...
};

// The cameras Aravis finds now (a GigE Vision discovery broadcast on every interface,
// about one second, and the USB3 Vision devices). Throws flexvi::Error only when Aravis
// itself fails; no camera is an empty list.
std::vector<CameraInfo> ListCameras();

// The camera of `found` that `name` names: its id, or a GigE Vision camera's IP address;
// nullopt when none does.
std::optional<CameraInfo> FindCamera(const std::vector<CameraInfo>& found, const std::string& name);

struct CaptureOptions {
  int count = 1;                       // frames (stereo: trigger rounds) to grab
  std::optional<double> exposure_us;   // unset: leave the camera's exposure time (microseconds)
  std::optional<double> gain_db;       // unset: leave the camera's gain (dB)
  std::string pixel_format;            // empty: leave the camera's; else Mono8, BayerRG8, RGB8, ...
  double timeout_ms = 2000;            // wait for a frame after its trigger
  double interval_s = 0;               // pause between triggers (time to move the board)
  int buffers = 8;                     // frame buffers queued on the stream
  int max_lost_frames = 3;             // frames that arrive incomplete and are triggered again
  void Check() const;
};

struct Frame {
  cv::Mat image;                 // CV_8UC1 (Mono8) or CV_8UC3 BGR (Bayer, RGB)
  std::string pixel_format;      // as the camera sent it
  uint64_t frame_id = 0;         // the camera's (GigE Vision: 16 bits, wraps, never 0)
  int64_t device_timestamp_ns = 0;  // the camera's clock (its own epoch unless PTP-synchronised)
  int64_t host_timestamp_ns = 0;    // the host's clock (CLOCK_REALTIME) when the frame arrived
  int trigger = 0;               // the trigger round (0-based) that asked for it
  std::string lost;              // non-empty: the frame arrived incomplete (why); no image
};

// What a camera was set to, read back after setting (cameras round to their steps).
struct CameraSettings {
  std::optional<double> exposure_us;  // unset: the camera has no exposure time control
  std::optional<double> gain_db;      // unset: the camera has no gain control
  std::string pixel_format;
  int width = 0;
  int height = 0;
};

// What a triggered capture needs of a camera: a camera, or a test's stand-in for one.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual void Trigger() = 0;
  virtual std::optional<Frame> WaitFrame(double timeout_ms) = 0;
};

class CaptureCamera : public FrameSource {
 public:
  // Opens the camera `id` (an id from ListCameras; an IP address works for GigE Vision).
  // Throws flexvi::Error naming the cameras found when there is no such camera.
  static std::unique_ptr<CaptureCamera> Open(const std::string& id);
  // The same with the cameras a discovery just found (ListCameras): no discovery of its own.
  static std::unique_ptr<CaptureCamera> Open(const std::string& id, const std::vector<CameraInfo>& found);
  ~CaptureCamera();
  CaptureCamera(const CaptureCamera&) = delete;
  CaptureCamera& operator=(const CaptureCamera&) = delete;

  const CameraInfo& Info() const;
  // Each throws flexvi::Error when the camera has no such control or the value is
  // outside its range (the message gives the range).
  void SetExposure(double exposure_us);
  void SetGain(double gain_db);
  void SetPixelFormat(const std::string& name);
  CameraSettings Settings() const;

  // Software-trigger mode, stream buffers queued, acquisition started.
  void StartTriggered(int buffers);
  // Sends one software trigger.
  void Trigger() override;
  // The next frame, or nullopt after `timeout_ms`. A frame that arrived incomplete (lost
  // packets, a timeout) comes back with `lost` saying why and no image; a buffer the stream
  // hands back unfilled is not a frame and is waited past. Throws flexvi::Error for a
  // format ConvertFrame cannot read.
  std::optional<Frame> WaitFrame(double timeout_ms) override;
  void Stop();

 private:
  CaptureCamera();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct LostFrame {
  int trigger = 0;       // the trigger round whose frame arrived incomplete
  uint64_t frame_id = 0;  // 0: the camera's id for it is unknown
  std::string reason;
};

struct CaptureResult {
  CameraInfo camera;
  CameraSettings settings;
  std::vector<Frame> frames;
  std::vector<LostFrame> lost;  // incomplete frames, each triggered again
};

// Opens `id`, applies `options`, grabs options.count frames by software trigger. A frame
// that arrives incomplete is triggered again (at most options.max_lost_frames in all, each
// in `lost`). Throws flexvi::Error for no such camera, a timeout, more incomplete frames than
// that, or frames lost between two triggers unseen (a gap in the frame ids).
CaptureResult CaptureFrames(const std::string& id, const CaptureOptions& options,
                            const ProgressFn& progress = nullptr);
// CaptureFrames' trigger loop on a started source (`id` names it in messages): the frames
// and the lost ones of `out`.
void GrabTriggered(FrameSource* source, const std::string& id, const CaptureOptions& options,
                   const ProgressFn& progress, CaptureResult* out);

// Which clock pairs the two cameras' frames.
enum class PairClock {
  kHost,    // arrival times on the host: always comparable, but include transfer jitter
  kDevice,  // the cameras' own clocks: only meaningful when they are PTP-synchronised
};

struct StereoCaptureOptions {
  CaptureOptions capture;            // count = trigger rounds; exposure and gain set on both
  // Pairs whose frames are farther apart in time are dropped with the reason. 5 ms: two
  // software triggers sent back to back reach GigE cameras well within 1 ms; on the host
  // clock a frame's transfer (about 11 ms for 1.4 Mpixel at 1 Gbit/s, shared by both
  // cameras on one link) can add a few ms.
  double max_pair_dt_ms = 5.0;
  PairClock clock = PairClock::kHost;
  void Check() const;
};

struct StereoFramePair {
  Frame left, right;
  double dt_ms = 0;                  // left minus right on the pairing clock
};

struct DroppedStereoFrame {
  int trigger = -1;                  // trigger round of the frame(s) concerned
  std::optional<Frame> left, right;  // the frames dropped (one may be missing)
  double dt_ms = 0;                  // left minus right when both exist
  std::string reason;
};

struct StereoCaptureResult {
  CameraInfo left_camera, right_camera;
  CameraSettings left_settings, right_settings;
  std::vector<StereoFramePair> pairs;
  std::vector<DroppedStereoFrame> dropped;
  std::string clock;                 // "host" or "device"
};

// Opens both cameras, triggers them back to back options.capture.count times, collects
// every frame each delivers (a trigger without a frame within the timeout is recorded),
// and pairs them with PairByTimestamp. Throws flexvi::Error for a missing camera, one
// camera twice (named alike, or once by its id and once by its address: refused before
// either is opened), or when no pair is left.
StereoCaptureResult CaptureStereo(const std::string& left_id, const std::string& right_id,
                                  const StereoCaptureOptions& options, const ProgressFn& progress = nullptr);

}  // namespace flexvi
