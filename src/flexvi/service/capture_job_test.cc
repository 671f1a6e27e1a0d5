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
}

}  // namespace
}  // namespace flexvi
