#include "flexvi/capture/camera_capture.h"

#include <arv.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "flexvi/capture/pixel_format.h"
#include "flexvi/core/error.h"
#include "flexvi/core/text.h"

namespace flexvi {

namespace {

// Aravis' device list is global and not thread-safe: every discovery and open holds this.
std::mutex& AravisMutex() {
  static std::mutex m;
  return m;
}

// Aravis reports problems through GLib's log (printed on stderr by default); the library
// prints nothing, so its messages are dropped here and failures come back as GErrors.
void QuietAravis() {
  static std::once_flag once;
  std::call_once(once, [] {
    g_log_set_handler("Aravis", static_cast<GLogLevelFlags>(G_LOG_LEVEL_MASK | G_LOG_FLAG_FATAL | G_LOG_FLAG_RECURSION),
                      [](const gchar*, GLogLevelFlags, const gchar*, gpointer) {}, nullptr);
  });
}

std::string Text(const char* s) { return s ? std::string(s) : std::string(); }

// Throws flexvi::Error("<what>: <GError message>") and frees the error when it is set.
void ThrowIf(GError* error, const std::string& what) {
  if (!error) return;
  const std::string message = ShortReason(error->message ? error->message : "unknown error", 200);
  g_error_free(error);
  throw Error(what + ": " + message);
}

std::string Num(double v) {
  char text[64];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

std::vector<CameraInfo> ListLocked() {
  arv_update_device_list();
  std::vector<CameraInfo> out;
  const unsigned n = arv_get_n_devices();
  for (unsigned i = 0; i < n; ++i) {
    CameraInfo c;
    c.id = Text(arv_get_device_id(i));
    c.vendor = Text(arv_get_device_vendor(i));
    c.model = Text(arv_get_device_model(i));
    c.serial = Text(arv_get_device_serial_nbr(i));
    c.address = Text(arv_get_device_address(i));
    c.protocol = Text(arv_get_device_protocol(i));
    out.push_back(c);
  }
  return out;
}

bool NextFrameId(uint64_t previous, uint64_t next) {
  if (next == previous + 1) return true;
  // GigE Vision block ids are 16 bits and skip 0.
  return previous == 65535 && (next == 1 || next == 0);
}

}  // namespace

void CaptureOptions::Check() const {
  Require(count >= 1 && count <= 100000, "capture count must be between 1 and 100000 frames");
  Require(!exposure_us || (std::isfinite(*exposure_us) && *exposure_us > 0),
          "exposure must be a positive number of microseconds");
  Require(!gain_db || std::isfinite(*gain_db), "gain must be a finite number of dB");
  Require(pixel_format.empty() || IsSupportedPixelFormat(pixel_format),
          "pixel format " + Quote(pixel_format) + " is not supported: give Mono8, BayerRG8, BayerGR8, BayerGB8, "
          "BayerBG8, RGB8 or BGR8");
  Require(std::isfinite(timeout_ms) && timeout_ms > 0 && timeout_ms <= 3.6e6,
          "frame timeout must be between 0 and 3600000 ms");
  Require(std::isfinite(interval_s) && interval_s >= 0 && interval_s <= 3600,
          "interval between triggers must be between 0 and 3600 s");
  Require(buffers >= 1 && buffers <= 256, "stream buffers must be between 1 and 256");
  Require(max_lost_frames >= 0 && max_lost_frames <= 1000, "max_lost_frames must be between 0 and 1000");
}

void StereoCaptureOptions::Check() const {
  capture.Check();
  Require(std::isfinite(max_pair_dt_ms) && max_pair_dt_ms > 0,
          "max_pair_dt must be a positive number of milliseconds");
}

std::vector<CameraInfo> ListCameras() {
  QuietAravis();
  std::lock_guard<std::mutex> lock(AravisMutex());
  return ListLocked();
}

struct CaptureCamera::Impl {
  ArvCamera* camera = nullptr;
  ArvStream* stream = nullptr;
  CameraInfo info;
  std::string pixel_format;  // of the running acquisition
  bool acquiring = false;

  ~Impl() {
    if (acquiring && camera) arv_camera_stop_acquisition(camera, nullptr);
    if (stream) g_object_unref(stream);
    if (camera) g_object_unref(camera);
  }
  std::string Name() const { return "camera " + Quote(info.id); }
};

CaptureCamera::CaptureCamera() : impl_(new Impl) {}
CaptureCamera::~CaptureCamera() = default;

std::optional<CameraInfo> FindCamera(const std::vector<CameraInfo>& found, const std::string& name) {
  for (const auto& c : found)
    if (c.id == name) return c;
  // An id that looks like an address is still an id: ids first.
  for (const auto& c : found)
    if (!c.address.empty() && c.address == name) return c;
  return std::nullopt;
}

std::unique_ptr<CaptureCamera> CaptureCamera::Open(const std::string& id) {
  QuietAravis();
  std::vector<CameraInfo> found;
  {
    std::lock_guard<std::mutex> lock(AravisMutex());
    found = ListLocked();
  }
  return Open(id, found);
}

std::unique_ptr<CaptureCamera> CaptureCamera::Open(const std::string& id, const std::vector<CameraInfo>& found) {
  QuietAravis();
  Require(!id.empty(), "no camera id given: give the id of one of the cameras found (ListCameras, `flexvi capture --list`)");
  std::lock_guard<std::mutex> lock(AravisMutex());
  const std::optional<CameraInfo> found_match = FindCamera(found, id);
  const CameraInfo* match = found_match ? &*found_match : nullptr;
  GInetAddress* ip = g_inet_address_new_from_string(id.c_str());
  const bool is_address = ip != nullptr;
  if (ip) g_object_unref(ip);
  if (!match && !is_address) {
    if (found.empty())
      throw Error("no camera " + Quote(id) + ": no camera found at all (check the camera's power and cable, that "
                  "it is on this host's subnet, and that no firewall blocks UDP port 3956)");
    std::string ids;
    for (const auto& c : found) ids += (ids.empty() ? "" : ", ") + Quote(c.id);
    throw Error("no camera " + Quote(id) + ": the cameras found are " + ids);
  }
  std::unique_ptr<CaptureCamera> out(new CaptureCamera);
  GError* error = nullptr;
  out->impl_->camera = arv_camera_new(id.c_str(), &error);
  if (!out->impl_->camera || error)
    ThrowIf(error ? error : g_error_new_literal(g_quark_from_static_string("flexvi"), 0, "no reply"),
            "camera " + Quote(id) + " was found but cannot be opened (is another program controlling it?)");
  if (match) {
    out->impl_->info = *match;
  } else {
    CameraInfo& c = out->impl_->info;
    c.id = Text(arv_camera_get_device_id(out->impl_->camera, nullptr));
    c.vendor = Text(arv_camera_get_vendor_name(out->impl_->camera, nullptr));
    c.model = Text(arv_camera_get_model_name(out->impl_->camera, nullptr));
    c.serial = Text(arv_camera_get_device_serial_number(out->impl_->camera, nullptr));
    c.address = id;
    c.protocol = arv_camera_is_gv_device(out->impl_->camera) ? "GigEVision" : "";
  }
  return out;
}

const CameraInfo& CaptureCamera::Info() const { return impl_->info; }

void CaptureCamera::SetExposure(double exposure_us) {
  ArvCamera* cam = impl_->camera;
  GError* error = nullptr;
  const bool available = arv_camera_is_exposure_time_available(cam, &error);
  ThrowIf(error, impl_->Name() + ": cannot read its exposure control");
  Require(available, impl_->Name() + " has no exposure time control: leave the exposure out");
  double lo = 0, hi = 0;
  arv_camera_get_exposure_time_bounds(cam, &lo, &hi, &error);
  ThrowIf(error, impl_->Name() + ": cannot read its exposure range");
  Require(exposure_us >= lo && exposure_us <= hi, "exposure " + Num(exposure_us) + " us is outside " +
                                                      impl_->Name() + "'s range [" + Num(lo) + ", " + Num(hi) + "] us");
  arv_camera_set_exposure_time_auto(cam, ARV_AUTO_OFF, nullptr);  // cameras without auto refuse it harmlessly
  arv_camera_set_exposure_time(cam, exposure_us, &error);
  ThrowIf(error, impl_->Name() + " refused exposure " + Num(exposure_us) + " us");
}

void CaptureCamera::SetGain(double gain_db) {
  ArvCamera* cam = impl_->camera;
  GError* error = nullptr;
  const bool available = arv_camera_is_gain_available(cam, &error);
  ThrowIf(error, impl_->Name() + ": cannot read its gain control");
  Require(available, impl_->Name() + " has no gain control: leave the gain out");
  double lo = 0, hi = 0;
  arv_camera_get_gain_bounds(cam, &lo, &hi, &error);
  ThrowIf(error, impl_->Name() + ": cannot read its gain range");
  Require(gain_db >= lo && gain_db <= hi,
          "gain " + Num(gain_db) + " dB is outside " + impl_->Name() + "'s range [" + Num(lo) + ", " + Num(hi) + "] dB");
  arv_camera_set_gain_auto(cam, ARV_AUTO_OFF, nullptr);
  arv_camera_set_gain(cam, gain_db, &error);
  ThrowIf(error, impl_->Name() + " refused gain " + Num(gain_db) + " dB");
}

void CaptureCamera::SetPixelFormat(const std::string& name) {
  Require(IsSupportedPixelFormat(name), "pixel format " + Quote(name) + " is not supported: give Mono8, a Bayer*8 "
                                        "format or RGB8");
  ArvCamera* cam = impl_->camera;
  GError* error = nullptr;
  guint n = 0;
  const char** formats = arv_camera_dup_available_pixel_formats_as_strings(cam, &n, &error);
  ThrowIf(error, impl_->Name() + ": cannot read its pixel formats");
  std::string offered;
  bool ok = false;
  for (guint i = 0; i < n; ++i) {
    const std::string f = Text(formats[i]);
    if (f == name) ok = true;
    if (IsSupportedPixelFormat(f)) offered += (offered.empty() ? "" : ", ") + f;
  }
  g_free(formats);
  Require(ok, impl_->Name() + " does not offer pixel format " + name +
                  (offered.empty() ? std::string(" nor any format flexvi reads") : " (it offers " + offered + ")"));
  arv_camera_set_pixel_format_from_string(cam, name.c_str(), &error);
  ThrowIf(error, impl_->Name() + " refused pixel format " + name);
}

CameraSettings CaptureCamera::Settings() const {
  ArvCamera* cam = impl_->camera;
  CameraSettings s;
  GError* error = nullptr;
  if (arv_camera_is_exposure_time_available(cam, nullptr)) {
    s.exposure_us = arv_camera_get_exposure_time(cam, &error);
    ThrowIf(error, impl_->Name() + ": cannot read its exposure time");
  }
  if (arv_camera_is_gain_available(cam, nullptr)) {
    s.gain_db = arv_camera_get_gain(cam, &error);
    ThrowIf(error, impl_->Name() + ": cannot read its gain");
  }
  s.pixel_format = Text(arv_camera_get_pixel_format_as_string(cam, &error));
  ThrowIf(error, impl_->Name() + ": cannot read its pixel format");
  int x = 0, y = 0;
  arv_camera_get_region(cam, &x, &y, &s.width, &s.height, &error);
  ThrowIf(error, impl_->Name() + ": cannot read its image size");
  return s;
}

void CaptureCamera::StartTriggered(int buffers) {
  ArvCamera* cam = impl_->camera;
  GError* error = nullptr;
  const bool software = arv_camera_is_software_trigger_supported(cam, &error);
  ThrowIf(error, impl_->Name() + ": cannot read its trigger controls");
  Require(software, impl_->Name() + " has no software trigger (TriggerSoftware): flexvi capture needs one");
  arv_camera_set_acquisition_mode(cam, ARV_ACQUISITION_MODE_CONTINUOUS, &error);
  ThrowIf(error, impl_->Name() + " refused continuous acquisition");
  arv_camera_set_trigger(cam, "Software", &error);
  ThrowIf(error, impl_->Name() + " refused software trigger mode");
  impl_->pixel_format = Text(arv_camera_get_pixel_format_as_string(cam, &error));
  ThrowIf(error, impl_->Name() + ": cannot read its pixel format");
  Require(IsSupportedPixelFormat(impl_->pixel_format),
          impl_->Name() + " sends pixel format " + Quote(impl_->pixel_format) +
              ", which flexvi does not read: set the camera to Mono8, a Bayer*8 format or RGB8");
  impl_->stream = arv_camera_create_stream(cam, nullptr, nullptr, &error);
  if (!impl_->stream && !error) error = g_error_new_literal(g_quark_from_static_string("flexvi"), 0, "no stream");
  ThrowIf(error, impl_->Name() + ": cannot open its image stream (for GigE Vision, check that the host's firewall "
                                 "lets UDP packets from the camera in)");
  const guint payload = arv_camera_get_payload(cam, &error);
  ThrowIf(error, impl_->Name() + ": cannot read its frame size");
  for (int i = 0; i < buffers; ++i) arv_stream_push_buffer(impl_->stream, arv_buffer_new_allocate(payload));
  arv_camera_start_acquisition(cam, &error);
  ThrowIf(error, impl_->Name() + " refused to start acquisition");
  impl_->acquiring = true;
}

void CaptureCamera::Trigger() {
  GError* error = nullptr;
  arv_camera_software_trigger(impl_->camera, &error);
  ThrowIf(error, impl_->Name() + " did not take a software trigger");
}

std::optional<Frame> CaptureCamera::WaitFrame(double timeout_ms) {
  Require(impl_->stream != nullptr, "internal: WaitFrame before StartTriggered");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double, std::milli>(timeout_ms);
  for (;;) {
    const double left_us =
        std::chrono::duration<double, std::micro>(deadline - std::chrono::steady_clock::now()).count();
    ArvBuffer* buffer = arv_stream_timeout_pop_buffer(impl_->stream, static_cast<guint64>(std::max(0.0, left_us)));
    if (!buffer) return std::nullopt;
    // The buffer goes back on the stream whatever happens below.
    struct Requeue {
      ArvStream* stream;
      ArvBuffer* buffer;
      ~Requeue() { arv_stream_push_buffer(stream, buffer); }
    } requeue{impl_->stream, buffer};
    const ArvBufferStatus status = arv_buffer_get_status(buffer);
    // A cleared buffer was never filled (seen on a loaded host): not a frame, so the
    // trigger's frame may still come.
    if (status == ARV_BUFFER_STATUS_CLEARED) continue;
    Frame f;
    f.pixel_format = impl_->pixel_format;
    f.frame_id = arv_buffer_get_frame_id(buffer);
    f.device_timestamp_ns = static_cast<int64_t>(arv_buffer_get_timestamp(buffer));
    f.host_timestamp_ns = static_cast<int64_t>(arv_buffer_get_system_timestamp(buffer));
    if (status != ARV_BUFFER_STATUS_SUCCESS) {
      static const std::map<int, std::string> names = {
          {ARV_BUFFER_STATUS_MISSING_PACKETS, "packets lost on the network (use a lower packet size or frame rate, "
                                              "a dedicated link, or jumbo frames)"},
          {ARV_BUFFER_STATUS_TIMEOUT, "it timed out while arriving"},
          {ARV_BUFFER_STATUS_SIZE_MISMATCH, "it was larger than the buffer (the image size changed)"},
          {ARV_BUFFER_STATUS_ABORTED, "acquisition was aborted"},
      };
      const auto it = names.find(status);
      f.lost = impl_->Name() + " lost frame " + std::to_string(f.frame_id) + ": " +
               (it != names.end() ? it->second : "status " + std::to_string(static_cast<int>(status)));
      return f;
    }
    size_t size = 0;
    const void* data = arv_buffer_get_image_data(buffer, &size);
    f.image = ConvertFrame(static_cast<const uint8_t*>(data), size, arv_buffer_get_image_width(buffer),
                           arv_buffer_get_image_height(buffer), impl_->pixel_format);
    return f;
  }
}

void CaptureCamera::Stop() {
  if (impl_->acquiring) {
    GError* error = nullptr;
    impl_->acquiring = false;
    arv_camera_stop_acquisition(impl_->camera, &error);
    ThrowIf(error, impl_->Name() + " did not stop acquisition");
  }
  if (impl_->stream) {
    g_object_unref(impl_->stream);
    impl_->stream = nullptr;
  }
}

namespace {

void Configure(CaptureCamera* camera, const CaptureOptions& o) {
  if (!o.pixel_format.empty()) camera->SetPixelFormat(o.pixel_format);
  if (o.exposure_us) camera->SetExposure(*o.exposure_us);
  if (o.gain_db) camera->SetGain(*o.gain_db);
}

void Pause(double seconds) {
  if (seconds > 0) std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
}

std::string Ms(double ms) {
  char text[64];
  std::snprintf(text, sizeof text, "%.0f ms", ms);
  return text;
}

}  // namespace

CaptureResult CaptureFrames(const std::string& id, const CaptureOptions& options, const ProgressFn& progress) {
  options.Check();
  auto camera = CaptureCamera::Open(id);
  Configure(camera.get(), options);
  CaptureResult out;
  out.camera = camera->Info();
  out.settings = camera->Settings();
  camera->StartTriggered(options.buffers);
  GrabTriggered(camera.get(), id, options, progress, &out);
  camera->Stop();
  return out;
}

void GrabTriggered(FrameSource* source, const std::string& id, const CaptureOptions& options,
                   const ProgressFn& progress, CaptureResult* out) {
  // The id the next frame should have; unknown (nullopt) at the start and after a lost frame
  // whose id the camera did not give.
  std::optional<uint64_t> last_id;
  for (int k = 0; k < options.count; ++k) {
    if (k > 0) Pause(options.interval_s);
    source->Trigger();
    std::optional<Frame> f = source->WaitFrame(options.timeout_ms);
    Require(f.has_value(), "camera " + Quote(id) + " sent no frame within " + Ms(options.timeout_ms) +
                               " of trigger " + std::to_string(k + 1) +
                               " (check the network, or give a longer timeout for long exposures)");
    const bool id_unknown = !f->lost.empty() && f->frame_id == 0;
    if (last_id && !id_unknown)
      Require(NextFrameId(*last_id, f->frame_id),
              "camera " + Quote(id) + " lost frames between frame ids " + std::to_string(*last_id) + " and " +
                  std::to_string(f->frame_id) + " (another program triggering it, or frames dropped on "
                  "the network): capture again");
    last_id = f->frame_id;
    if (id_unknown) last_id.reset();
    if (!f->lost.empty()) {
      out->lost.push_back({k, f->frame_id, f->lost});
      Require(static_cast<int>(out->lost.size()) <= options.max_lost_frames,
              f->lost + " (" + std::to_string(out->lost.size()) + " incomplete frames, more than max_lost_frames " +
                  std::to_string(options.max_lost_frames) + "): check the link to the camera, then capture again");
      --k;  // the same trigger round again
      continue;
    }
    f->trigger = k;
    out->frames.push_back(std::move(*f));
    if (progress) progress("capturing", out->frames.size(), options.count);
  }
}

StereoCaptureResult CaptureStereo(const std::string& left_id, const std::string& right_id,
                                  const StereoCaptureOptions& options, const ProgressFn& progress) {
  options.Check();
  Require(left_id != right_id, "the left and right camera are one camera (" + Quote(left_id) + "): give two ids");
  const CaptureOptions& o = options.capture;
  // One camera named twice (by its id and by its address) is refused before it is opened:
  // opened twice, the second open waits for control of the camera until a register timeout.
  const std::vector<CameraInfo> found = ListCameras();
  const auto one_camera = [&](const std::string& id) {
    throw Error("the left and right camera are one camera (" + Quote(id) + ", given as " + Quote(left_id) +
                " and " + Quote(right_id) + "): give two cameras");
  };
  const std::optional<CameraInfo> left_found = FindCamera(found, left_id), right_found = FindCamera(found, right_id);
  if (left_found && right_found && left_found->id == right_found->id) one_camera(left_found->id);
  auto left = CaptureCamera::Open(left_id, found);
  // A camera the discovery missed (another subnet) is known once opened: by its address.
  if (FindCamera({left->Info()}, right_id)) one_camera(left->Info().id);
  auto right = CaptureCamera::Open(right_id, found);
  if (FindCamera({right->Info()}, left_id) || left->Info().id == right->Info().id) one_camera(right->Info().id);
  Configure(left.get(), o);
  Configure(right.get(), o);
  StereoCaptureResult out;
  out.left_camera = left->Info();
  out.right_camera = right->Info();
  out.left_settings = left->Settings();
  out.right_settings = right->Settings();
  out.clock = options.clock == PairClock::kHost ? "host" : "device";
  left->StartTriggered(o.buffers);
  right->StartTriggered(o.buffers);
  std::vector<Frame> frames[2];
  std::map<int, std::string> missing[2];  // trigger -> why that camera has no frame for it
  CaptureCamera* cams[2] = {left.get(), right.get()};
  auto wait = [&](int side, int trigger, double timeout_ms) {
    try {
      std::optional<Frame> f = cams[side]->WaitFrame(timeout_ms);
      if (!f) return false;
      if (!f->lost.empty()) {
        missing[side][trigger] = f->lost;
        return true;
      }
      f->trigger = trigger;
      frames[side].push_back(std::move(*f));
    } catch (const Error& e) {
      missing[side][trigger] = e.what();
    }
    return true;
  };
  for (int k = 0; k < o.count; ++k) {
    if (k > 0) Pause(o.interval_s);
    left->Trigger();
    right->Trigger();
    for (int side = 0; side < 2; ++side)
      if (!wait(side, k, o.timeout_ms))
        missing[side][k] = std::string(side == 0 ? "left" : "right") + " camera sent no frame within " +
                           Ms(o.timeout_ms) + " of trigger " + std::to_string(k + 1);
    if (progress) progress("capturing", k + 1, o.count);
  }
  // Frames that arrived after their trigger's timeout are still paired by time.
  for (int side = 0; side < 2; ++side)
    while (wait(side, o.count - 1, 50)) {
    }
  left->Stop();
  right->Stop();

  std::vector<int64_t> t[2];
  for (int side = 0; side < 2; ++side)
    for (const Frame& f : frames[side])
      t[side].push_back(options.clock == PairClock::kHost ? f.host_timestamp_ns : f.device_timestamp_ns);
  const TimestampPairing pairing = PairByTimestamp(t[0], t[1], options.max_pair_dt_ms);
  for (const TimestampPair& p : pairing.pairs) out.pairs.push_back({frames[0][p.left], frames[1][p.right], p.dt_ms});
  std::set<int> reported[2];
  for (const UnpairedFrame& u : pairing.dropped) {
    DroppedStereoFrame d;
    d.dt_ms = u.dt_ms;
    d.reason = u.reason;
    if (u.left >= 0) d.left = frames[0][u.left];
    if (u.right >= 0) d.right = frames[1][u.right];
    d.trigger = d.left ? d.left->trigger : d.right->trigger;
    // A frame alone: say why its partner is missing when that is known.
    const int other = u.left >= 0 ? 1 : 0;
    if ((u.left < 0 || u.right < 0) && missing[other].count(d.trigger)) {
      d.reason = missing[other][d.trigger];
      reported[other].insert(d.trigger);
    }
    out.dropped.push_back(std::move(d));
  }
  for (int side = 0; side < 2; ++side)
    for (const auto& [trigger, why] : missing[side])
      if (!reported[side].count(trigger)) {
        DroppedStereoFrame d;
        d.trigger = trigger;
        d.reason = why;
        out.dropped.push_back(std::move(d));
      }
  std::sort(out.dropped.begin(), out.dropped.end(),
            [](const DroppedStereoFrame& a, const DroppedStereoFrame& b) { return a.trigger < b.trigger; });
  Require(!out.pairs.empty(), "no stereo pair from " + std::to_string(o.count) + " triggers: " +
                                  (out.dropped.empty() ? std::string("no frames") : out.dropped[0].reason) +
                                  (options.max_pair_dt_ms < 1 ? " (is max_pair_dt too small?)" : ""));
  return out;
}

}  // namespace flexvi
