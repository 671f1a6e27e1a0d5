#include "flexvi/capture/simulated_camera.h"

#include <arv.h>
#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netinet/in.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <thread>

#include "flexvi/core/error.h"

namespace flexvi {

struct SimulatedCamera::State {
  SimulatedCameraOptions options;
  ArvGvFakeCamera* gv = nullptr;
  std::atomic<int> filled{0};
  std::atomic<int> sent{0};
  bool locked = false;  // holds a share of the host's simulator lock
};

namespace {

// One lock for every simulator on this host, held by the processes running one (a file in
// the temp folder, flock; shared by the simulators of one process). Aravis' simulator binds
// GigE Vision's fixed control port shared (SO_REUSEADDR), so a second process's simulator
// on the same address starts as well, and a test then talks to whichever camera answers
// (measured: another process's simulators up, the stereo test paired the wrong camera's
// frames). ctest's RESOURCE_LOCK keeps one ctest's tests apart, not two ctest runs.
constexpr double kLockWaitS = 240;   // another process's tests hold it for seconds at a time
constexpr double kPortWaitS = 30;    // a simulator not taking the lock (arv-fake-gv-camera-0.8)
std::mutex lock_mutex;
int lock_fd = -1;
int lock_users = 0;

std::string LockPath() {
  return (std::filesystem::temp_directory_path() / "flexvi-aravis-simulator.lock").string();
}

void AcquireHostLock() {
  std::lock_guard<std::mutex> guard(lock_mutex);
  if (lock_users++ > 0) return;
  const std::string path = LockPath();
  // Not a link, not a FIFO another user put there: a regular file or nothing.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CREAT | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK, 0666);
  struct stat st;
  if (fd >= 0 && (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode))) {
    ::close(fd);
    --lock_users;
    throw Error("the simulator lock " + path + " is not a regular file: remove it");
  }
  if (fd < 0) {
    --lock_users;
    throw Error("cannot open the simulator lock " + path + ": " + std::strerror(errno));
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(kLockWaitS);
  while (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      ::close(fd);
      --lock_users;
      throw Error("another process ran Aravis' simulator for " + std::to_string(static_cast<int>(kLockWaitS)) +
                  " s (lock " + path + ")");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  lock_fd = fd;
}

void ReleaseHostLock() {
  std::lock_guard<std::mutex> guard(lock_mutex);
  if (--lock_users > 0) return;
  ::close(lock_fd);  // releases the flock
  lock_fd = -1;
}

// Whether GigE Vision's control port on `address` is free: a bind without SO_REUSEADDR
// fails while any other socket holds it, shared or not.
bool ControlPortFree(const std::string& address) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(3956);
  const bool parsed = ::inet_pton(AF_INET, address.c_str(), &a.sin_addr) == 1;
  const bool free = parsed && ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  ::close(fd);
  return free || !parsed;  // an address that is not IPv4 is the simulator's to refuse
}

void Fill(ArvBuffer* buffer, void* data, guint32, guint32, ArvPixelFormat format) {
  auto* s = static_cast<SimulatedCamera::State*>(data);
  const int n = s->filled++;
  const auto& o = s->options;
  const int w = arv_buffer_get_image_width(buffer), h = arv_buffer_get_image_height(buffer);
  size_t size = 0;
  // The simulator checked that the buffer holds a whole frame; its size is set after this.
  auto* pixels = static_cast<uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, &size)));
  const cv::Mat* scene = o.scenes.empty() ? nullptr : &o.scenes[n % o.scenes.size()];
  if (scene && scene->cols == w && scene->rows == h && scene->type() == CV_8UC1) {
    if (format == ARV_PIXEL_FORMAT_RGB_8_PACKED || format == ARV_PIXEL_FORMAT_BGR_8_PACKED) {
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) std::memset(pixels + 3 * (static_cast<size_t>(y) * w + x), scene->at<uint8_t>(y, x), 3);
    } else {
      for (int y = 0; y < h; ++y) std::memcpy(pixels + static_cast<size_t>(y) * w, scene->ptr<uint8_t>(y), w);
    }
  } else {
    const int channels = (format == ARV_PIXEL_FORMAT_RGB_8_PACKED || format == ARV_PIXEL_FORMAT_BGR_8_PACKED) ? 3 : 1;
    for (size_t i = 0; i < static_cast<size_t>(w) * h * channels; ++i) pixels[i] = static_cast<uint8_t>((i + n) % 251);
  }
  // The width register is read for the next frame after this one is filled: widen it
  // for an oversized frame, restore it after.
  if (s->gv && (o.oversized.count(n + 1) || o.oversized.count(n)))
    arv_fake_camera_write_register(arv_gv_fake_camera_get_fake_camera(s->gv), ARV_FAKE_CAMERA_REGISTER_WIDTH,
                                   o.width + (o.oversized.count(n + 1) ? 16 : 0));
  const auto late = o.late_ms.find(n);
  if (late != o.late_ms.end()) {
    arv_buffer_set_timestamp(buffer, arv_buffer_get_timestamp(buffer) + static_cast<guint64>(late->second * 1e6));
    g_usleep(static_cast<gulong>(late->second * 1000));
  }
  ++s->sent;
}

}  // namespace

std::string LocalNetworkAddress() {
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return "";
  std::string out;
  for (ifaddrs* i = list; i && out.empty(); i = i->ifa_next) {
    if (!i->ifa_addr || i->ifa_addr->sa_family != AF_INET) continue;
    if (!(i->ifa_flags & IFF_UP) || (i->ifa_flags & (IFF_LOOPBACK | IFF_POINTOPOINT))) continue;
    char text[INET_ADDRSTRLEN] = {};
    if (inet_ntop(AF_INET, &reinterpret_cast<sockaddr_in*>(i->ifa_addr)->sin_addr, text, sizeof text)) out = text;
  }
  freeifaddrs(list);
  return out;
}

SimulatedCamera::SimulatedCamera(const SimulatedCameraOptions& options) : state_(new State) {
  state_->options = options;
  Require(options.width > 0 && options.width <= ARV_FAKE_CAMERA_SENSOR_WIDTH && options.height > 0 &&
              options.height <= ARV_FAKE_CAMERA_SENSOR_HEIGHT,
          "simulated camera size must be at most 2048 x 2048");
  AcquireHostLock();
  state_->locked = true;
  struct Unlock {  // on a failure below
    State* s;
    ~Unlock() {
      if (s && s->locked) {
        if (s->gv) g_object_unref(s->gv);
        s->gv = nullptr;
        ReleaseHostLock();
        s->locked = false;
      }
    }
  } unlock{state_.get()};
  // The lock keeps flexvi's simulators apart; a simulator of another program holding the
  // port (arv-fake-gv-camera-0.8 in capture_test.sh) is waited for.
  for (const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(kPortWaitS);
       !ControlPortFree(options.address);) {
    if (std::chrono::steady_clock::now() > deadline)
      throw Error("GigE Vision's control port 3956 on " + options.address + " stayed taken by another program for " +
                  std::to_string(static_cast<int>(kPortWaitS)) + " s");
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  state_->gv = arv_gv_fake_camera_new_full(options.address.c_str(), options.serial.c_str(), nullptr);
  if (!state_->gv || !arv_gv_fake_camera_is_running(state_->gv))
    throw Error("Aravis' GigE Vision camera simulator could not start on " + options.address +
                " (UDP port 3956 taken, or no interface with that address)");
  ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(state_->gv);
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_WIDTH, options.width);
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_HEIGHT, options.height);
  // The simulator looks for a software trigger at this rate (Aravis' default, 25 Hz, would
  // serve two cameras' triggers up to 40 ms apart).
  arv_fake_camera_set_trigger_frequency(fake, 1000.0);
  arv_fake_camera_set_fill_pattern(fake, Fill, state_.get());
  unlock.s = nullptr;  // running: the destructor releases
}

SimulatedCamera::~SimulatedCamera() {
  if (state_->gv) g_object_unref(state_->gv);
  if (state_->locked) ReleaseHostLock();
}

std::string SimulatedCamera::Id() const { return "Aravis-Fake-" + state_->options.serial; }
int SimulatedCamera::FramesSent() const { return state_->sent; }

}  // namespace flexvi
