// The service's `capture` op against Aravis' GigE Vision simulator showing boards
// rendered through a known camera: one job captures the views, writes them inside the
// image roots and calibrates them; the version in the registry recovers the camera.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "flexvi/capture/simulated_camera.h"
#include "flexvi/core/error.h"
#include "flexvi/io/camera_yaml.h"
#include "flexvi/service/capture_job.h"
#include "flexvi/service/service.h"
#include "flexvi/synth/render.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace flexvi {
namespace {

// The simulator's camera (the truth).
Camera TrueCamera() {
  return Camera(640, 480, DistortionModel::kOpenCV5,
                {700.0, 698.0, 322.0, 236.0, -0.12, 0.08, 0.0005, -0.0003, 0.0, 0, 0, 0});
}

class ServiceCaptureTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("flexvi_service_capture_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "root");
    options_.db = (dir_ / "cell.sqlite").string();
    options_.image_roots = {(dir_ / "root").string()};
  }
  void TearDown() override { fs::remove_all(dir_); }
  static json Call(Service& s, const json& request) { return json::parse(s.Handle(request.dump())); }
  static json Wait(Service& s, int64_t job) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(240);
    for (;;) {
      json r = Call(s, {{"version", 1}, {"op", "job"}, {"job", job}});
      const std::string state = r.value("state", "");
      if ((state != "queued" && state != "running") || std::chrono::steady_clock::now() > deadline) return r;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  json Request(const std::string& camera, const std::string& out) const {
    return {{"version", 1}, {"op", "capture"}, {"device", "cell1/cam1"}, {"camera", camera}, {"count", 12},
            {"pattern", "chessboard:9x7:20"}, {"out", out}, {"approve", true},
            {"capture", {{"exposure_us", 5000}, {"pixel_format", "Mono8"}}},
            {"options", {{"std_dev_method", "covariance"}}}};
  }
  fs::path dir_;
  ServeOptions options_;
};

TEST_F(ServiceCaptureTest, CapturesThenCalibratesAsOneJob) {
  const Camera truth = TrueCamera();
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  SimulatedCameraOptions o;
  o.serial = "FLEXVISERVE";
  PoseSamplingOptions poses;
  poses.min_distance = 300;
  poses.max_distance = 550;
  const TargetRenderer renderer(truth, pattern);
  for (const Rigid3& T : RandomTargetPoses(truth, pattern, 12, 31, poses))
    o.scenes.push_back(renderer.Render(T, 0.7, 1.0, o.scenes.size()));
  std::unique_ptr<SimulatedCamera> sim;
  try {
    sim = std::make_unique<SimulatedCamera>(o);
  } catch (const Error& e) {
    GTEST_SKIP() << "Aravis' camera simulator cannot run in this environment: " << e.what();
  }
  Service service(options_);
  const std::string out = (dir_ / "root" / "views").string();
  const json accepted = Call(service, Request(sim->Id(), out));
  ASSERT_TRUE(accepted["ok"].get<bool>()) << accepted.dump();
  const json done = Wait(service, accepted["job"].get<int64_t>());
  ASSERT_EQ(done["state"], "done") << done.dump();
  EXPECT_EQ(sim->FramesSent(), 12);
  EXPECT_TRUE(fs::exists(out + "/capture.json"));
  EXPECT_TRUE(fs::exists(out + "/frame_011.png"));
  const json current = Call(service, {{"version", 1}, {"op", "current"}, {"device", "cell1/cam1"}});
  ASSERT_TRUE(current["ok"].get<bool>()) << current.dump();
  // The version holds the captured frames' hashes and the capture's settings.
  const auto record = service.registry().Current("cell1/cam1");
  ASSERT_TRUE(record.has_value());
  const json inputs = json::parse(record->inputs_json);
  EXPECT_EQ(inputs.size(), 12u);
  const json applied = json::parse(record->options_json);
  EXPECT_EQ(applied["capture"]["camera"], sim->Id());
  EXPECT_EQ(applied["capture"]["exposure_us"], 5000.0);
  // The calibration recovers the rendered camera (tolerance 1.5 px, 12 views).
  const Camera got = ParseOpenCVCamera(record->opencv_yaml, "the registry");
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(got.params()[i], truth.params()[i], 1.5) << "intrinsic " << i;
}

TEST_F(ServiceCaptureTest, StereoCapturesPairsThenCalibratesTheRigAsOneJob) {
  // GigE Vision's control port is fixed: the second camera answers on the host's network
  // address (the simulator test's set-up, capture_test.cc).
  const std::string second = LocalNetworkAddress();
  if (second.empty()) GTEST_SKIP() << "a second simulated camera needs a network interface besides loopback; none is up";
  const Camera truth = TrueCamera();
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  const Rigid3 T_right_left(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-80, 0, 0));
  SimulatedCameraOptions lo, ro;
  lo.serial = "FLEXVISRVL";
  ro.serial = "FLEXVISRVR";
  ro.address = second;
  PoseSamplingOptions poses;
  poses.min_distance = 350;
  poses.max_distance = 600;
  const TargetRenderer renderer(truth, pattern);
  for (const Rigid3& T : RandomTargetPoses(truth, pattern, 60, 5, poses)) {
    bool inside = true;
    for (const auto& p : renderer.TruePoints(T_right_left * T))
      inside = inside && p.x() > 15 && p.y() > 15 && p.x() < 625 && p.y() < 465;
    if (!inside) continue;
    lo.scenes.push_back(renderer.Render(T, 0.7, 1.0, lo.scenes.size()));
    ro.scenes.push_back(renderer.Render(T_right_left * T, 0.7, 1.0, 100 + ro.scenes.size()));
    if (lo.scenes.size() == 12) break;
  }
  ASSERT_EQ(lo.scenes.size(), 12u);
  std::unique_ptr<SimulatedCamera> left, right;
  try {
    left = std::make_unique<SimulatedCamera>(lo);
    right = std::make_unique<SimulatedCamera>(ro);
  } catch (const Error& e) {
    GTEST_SKIP() << "Aravis' camera simulator cannot run in this environment: " << e.what();
  }
  Service service(options_);
  const std::string out = (dir_ / "root" / "rig").string();
  json request = Request("", out);
  request.erase("camera");
  request["device"] = "cell1/rig";
  request["stereo"] = {left->Id(), right->Id()};
  // Wide: the simulators share a loaded test machine (capture_test.cc). Triggers 0.3 s
  // apart: with triggers back to back, one run in five here paired frames of different
  // scenes throughout (the simulator fills frames by its own count, so one frame filled and
  // not delivered shifts every later scene) and the job failed, as it should, with "only
  // 0 of 12 pairs agree".
  request["capture"]["max_pair_dt_ms"] = 150;
  request["capture"]["interval_s"] = 0.3;
  const json accepted = Call(service, request);
  ASSERT_TRUE(accepted["ok"].get<bool>()) << accepted.dump();
  const json done = Wait(service, accepted["job"].get<int64_t>());
  ASSERT_EQ(done["state"], "done") << done.dump();
  EXPECT_EQ(done["kind"], "stereo");
  EXPECT_TRUE(fs::exists(out + "/pairs.txt"));
  const json& c = done["calibration"];
  EXPECT_EQ(c["kind"], "stereo");
  EXPECT_EQ(c["options"]["capture"]["stereo"], json({left->Id(), right->Id()}));
  const int pairs = c["options"]["capture"]["pairs"];
  // A loaded machine may lose a frame (capture_test.cc allows one): at least 11 of 12 pairs.
  EXPECT_GE(pairs, 11) << c["options"]["capture"];
  const json& r = c["result"];
  // The solver's own gate rejects a few captured pairs here (3 of 12 at 1.2 to 2.7 px for one
  // board pose fitting both views, gate 0.8 px, each with its reason); the rig from the rest.
  const int used = r["pairs_used"];
  EXPECT_GE(3 * used, 2 * pairs) << r["pairs"];
  for (const auto& p : r["pairs"])
    if (!p["used"].get<bool>()) EXPECT_FALSE(p["reason"].get<std::string>().empty()) << p;

  const Eigen::Vector3d t(r["T"][0], r["T"][1], r["T"][2]);
  std::printf("stereo capture -> calibrate: %d pairs (%d used), T %.3f %.3f %.3f mm (truth -80 0 0), fx %.2f %.2f (truth 700)\n",
              pairs, used, t.x(), t.y(), t.z(), r["M1"][0][0].get<double>(), r["M2"][0][0].get<double>());
  EXPECT_LT((t - T_right_left.translation()).norm(), 1.0) << t.transpose();
  for (const char* m : {"M1", "M2"})
    for (int i = 0; i < 2; ++i) EXPECT_NEAR(r[m][i][i].get<double>(), truth.params()[i], 2.0) << m;
  // Exported as the stereo YAML.
  const json yaml = Call(service, {{"version", 1}, {"op", "export"}, {"device", "cell1/rig"}, {"format", "opencv"}});
  EXPECT_NE(yaml.value("text", "").find("M2:"), std::string::npos) << yaml.dump().substr(0, 300);
  // 'camera' and 'stereo' together are refused.
  request["camera"] = left->Id();
  const json both = Call(service, request);
  EXPECT_NE(both.value("error", "").find("not both"), std::string::npos) << both.dump();
}

TEST_F(ServiceCaptureTest, RefusesBadRequestsAtOnce) {
  Service service(options_);
  const std::string out = (dir_ / "root" / "views").string();
  auto refused = [&](json request, const std::string& want) {
    const json r = Call(service, request);
    EXPECT_FALSE(r["ok"].get<bool>()) << request.dump();
    EXPECT_NE(r.value("error", "").find(want), std::string::npos) << r.dump();
  };
  json r = Request("Aravis-Fake-X", (dir_ / "elsewhere").string());
  refused(r, "out");
  r = Request("Aravis-Fake-X", out);
  r["count"] = 0;
  refused(r, "'count' must be in [1, 1000]");
  r = Request("Aravis-Fake-X", out);
  r["capture"]["shutter"] = 3;
  refused(r, "unknown capture setting 'shutter'");
  r = Request("Aravis-Fake-X", out);
  r["capture"]["exposure_us"] = -5;
  refused(r, "exposure");
  r = Request("Aravis-Fake-X", out);
  r["options"]["no_such_option"] = true;
  refused(r, "unknown option");
  r = Request("Aravis-Fake-X", out);
  r.erase("camera");
  refused(r, "'camera' is missing");
  // A camera that is not there fails the job, with the capture's message, and writes nothing.
  const json accepted = Call(service, Request("no-such-camera", out));
  ASSERT_TRUE(accepted["ok"].get<bool>()) << accepted.dump();
  const json failed = Wait(service, accepted["job"].get<int64_t>());
  EXPECT_EQ(failed["state"], "failed");
  EXPECT_NE(failed.value("error", "").find("no camera 'no-such-camera'"), std::string::npos) << failed.dump();
  EXPECT_FALSE(fs::exists(out));
  // A folder inside the root that links outside: the frames would land outside. Refused
  // at once, with the message of a parent folder that is missing (attack round 3, issue
  // 24, finding 5: a missing parent was refused at once and one outside queued, which
  // told what exists outside the roots), before any camera is opened; nothing is written
  // there.
  fs::create_directories(dir_ / "elsewhere" / "exists");
  fs::create_directory_symlink(dir_ / "elsewhere", dir_ / "root" / "linked");
  const std::string same =
      "the parent folder of 'out' does not exist inside the service's image roots "
      "(--image-root), links resolved: "
      "give a folder inside them";
  for (const char* parent : {"linked", "linked/exists", "linked/missing", "missing"}) {
    const json linked = Call(
        service, Request("no-such-camera", (dir_ / "root" / parent / "views").string()));
    EXPECT_FALSE(linked["ok"].get<bool>()) << parent;
    EXPECT_EQ(linked.value("error", ""), same) << parent;
  }
  EXPECT_FALSE(fs::exists(dir_ / "elsewhere" / "views"));
  EXPECT_TRUE(fs::is_empty(dir_ / "elsewhere" / "exists"));
}

}  // namespace
}  // namespace flexvi
