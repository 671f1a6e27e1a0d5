// For tests: Aravis' GigE Vision camera simulator (ArvGvFakeCamera) running inside the
// calling process on 127.0.0.1, found and opened like a real camera (by this process or
// another one, e.g. `flexvi capture`), whose frames are images the caller gives (rendered
// boards from synth/render.h) instead of Aravis' test ramp. Not part of the installed
// library.
#pragma once

#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

namespace flexvi {

struct SimulatedCameraOptions {
  std::string serial = "FLEXVI01";  // the camera's id becomes "Aravis-Fake-<serial>"
  // The host address it answers on. GigE Vision's control port is fixed (3956), so a
  // second simulated camera needs a second address: LocalNetworkAddress().
  std::string address = "127.0.0.1";
  int width = 640;                  // image size (Aravis' simulator allows up to 2048)
  int height = 480;
  // 8-bit greyscale scenes (width x height) sent in turn, cycling; empty: Aravis' ramp.
  // Bayer formats get the scene as their mosaic (a grey scene), RGB8/BGR8 it in each channel.
  std::vector<cv::Mat> scenes;
  // Frame number (0-based, counting the frames this camera sent) -> milliseconds added to
  // that frame's camera timestamp, and by which its sending is delayed (a late exposure).
  std::map<int, double> late_ms;
  // Frame numbers (as late_ms) sent 16 pixels wider than the stream expects: the host's
  // stream marks them incomplete (a size mismatch), as a real link marks lost packets.
  std::set<int> oversized;
};

// The IPv4 address of this host's first network interface that is up and not loopback
// (packets between the host's own addresses never leave it), or "" when there is none.
std::string LocalNetworkAddress();

class SimulatedCamera {
 public:
  // Starts the simulator; throws flexvi::Error when it cannot run here (no such address,
  // GigE Vision's UDP port 3956 taken). Waits first, up to minutes, while another process
  // runs simulators (a host-wide lock file, flexvi-aravis-simulator.lock in the temp
  // folder) and while another program holds the port: two simulators on one address
  // would both start and answer in turn.
  explicit SimulatedCamera(const SimulatedCameraOptions& options);
  ~SimulatedCamera();
  SimulatedCamera(const SimulatedCamera&) = delete;
  SimulatedCamera& operator=(const SimulatedCamera&) = delete;
  std::string Id() const;
  int FramesSent() const;

  struct State;  // shared with the simulator's thread

 private:
  std::unique_ptr<State> state_;
};

}  // namespace flexvi
