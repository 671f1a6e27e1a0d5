// flexvi_simulated_cameras: Aravis' GigE Vision camera simulator on 127.0.0.1 showing
// boards rendered through a known camera, for the command-line test of `flexvi capture`
// (apps/flexvi/capture_test.sh). Test tool, not installed.
//
//   flexvi_simulated_cameras [--pattern chessboard:9x7:20] [--views 15] SERIAL [SERIAL2]
//
// The camera: 640 x 480, fx 700, fy 698, cx 322, cy 236, k1 -0.12, k2 0.08, p1 0.0005,
// p2 -0.0003. One serial: a camera on 127.0.0.1. Two: a stereo rig, the second camera
// 80 mm along the first's x axis (views with the board in both), answering on the host's
// network address (GigE Vision's control port is fixed, one camera an address); when the
// host has none, only the first. Prints "ready ID [ID2]" on stdout (or "unavailable:
// REASON" and exits 3), then runs until its standard input closes.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "flexvi/capture/simulated_camera.h"
#include "flexvi/core/error.h"
#include "flexvi/synth/render.h"

int main(int argc, char** argv) {
  using namespace flexvi;
  std::string pattern_text = "chessboard:9x7:20";
  int views = 15;
  std::vector<std::string> serials;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--pattern" && i + 1 < argc) pattern_text = argv[++i];
    else if (a == "--views" && i + 1 < argc) views = std::atoi(argv[++i]);
    else serials.push_back(a);
  }
  if (serials.empty() || serials.size() > 2 || views < 1) {
    std::fprintf(stderr, "usage: flexvi_simulated_cameras [--pattern P] [--views N] SERIAL [SERIAL2]\n");
    return 2;
  }
  try {
    const Camera camera(640, 480, DistortionModel::kOpenCV5,
                        {700.0, 698.0, 322.0, 236.0, -0.12, 0.08, 0.0005, -0.0003, 0.0, 0, 0, 0});
    const Pattern pattern = Pattern::Parse(pattern_text);
    const TargetRenderer renderer(camera, pattern);
    PoseSamplingOptions poses;
    poses.min_distance = 350;
    poses.max_distance = 600;
    // The right camera 80 mm along the left camera's x axis.
    const Rigid3 T_right_left(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-80, 0, 0));
    std::vector<cv::Mat> left, right;
    uint64_t seed = 3;
    while (static_cast<int>(left.size()) < views && seed < 1000) {
      for (const Rigid3& T : RandomTargetPoses(camera, pattern, 4 * views, seed++, poses)) {
        if (static_cast<int>(left.size()) == views) break;
        if (serials.size() == 2) {
          bool inside = true;
          for (const auto& p : renderer.TruePoints(T_right_left * T))
            inside = inside && p.x() > 15 && p.y() > 15 && p.x() < 625 && p.y() < 465;
          if (!inside) continue;
          right.push_back(renderer.Render(T_right_left * T, 0.7, 1.0, 100 + left.size()));
        }
        left.push_back(renderer.Render(T, 0.7, 1.0, left.size()));
      }
    }
    std::vector<std::unique_ptr<SimulatedCamera>> sims;
    const std::string second = LocalNetworkAddress();
    if (serials.size() == 2 && second.empty())
      std::fprintf(stderr, "flexvi_simulated_cameras: no network interface besides loopback: one camera only\n");
    for (size_t i = 0; i < serials.size() && (i == 0 || !second.empty()); ++i) {
      SimulatedCameraOptions o;
      o.serial = serials[i];
      o.address = i == 0 ? "127.0.0.1" : second;
      o.scenes = i == 0 ? left : right;
      sims.push_back(std::make_unique<SimulatedCamera>(o));
    }
    std::printf("ready");
    for (const auto& s : sims) std::printf(" %s", s->Id().c_str());
    std::printf("\n");
    std::fflush(stdout);
    std::string line;
    while (std::getline(std::cin, line)) {
    }
  } catch (const Error& e) {
    std::printf("unavailable: %s\n", e.what());
    std::fflush(stdout);
    return 3;
  }
  return 0;
}
