#include "flexvi/service/service.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include <opencv2/imgcodecs.hpp>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/process.h"
#include "flexvi/io/camera_yaml.h"
#include "flexvi/io/json_values.h"
#include "flexvi/service/curve_keys.h"
#include "flexvi/synth/handeye_poses.h"
#include "flexvi/synth/render.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace flexvi {
namespace {

class ServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("flexvi_service_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "root");
    fs::create_directories(dir_ / "outside");
    options_.db = P("cell.sqlite");
    options_.image_roots = {P("root")};
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string P(const std::string& name) const { return (dir_ / name).string(); }
  // A rendered set of the example camera (the truth) in root/NAME.
  void Render(const std::string& name, int views) {
    SynthSetOptions o;
    o.num_views = views;
    o.seed = 3;
    WriteSyntheticCameraSet(P("root/" + name), ExampleCamera(), Pattern::Parse("chessboard:9x7:20"), o);
  }
  static json Call(Service& s, const json& request) { return json::parse(s.Handle(request.dump())); }
  // Polls `job` until it leaves queued and running (at most 240 s).
  static json Wait(Service& s, int64_t job) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(240);
    for (;;) {
      json r = Call(s, {{"version", 1}, {"op", "job"}, {"job", job}});
      const std::string state = r.value("state", "");
      if ((state != "queued" && state != "running") || std::chrono::steady_clock::now() > deadline) return r;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  json CameraRequest(const std::string& images, const std::string& device = "cell1/cam1") const {
    return {{"version", 1}, {"op", "calibrate"}, {"kind", "camera"}, {"device", device}, {"images", images},
            {"pattern", "chessboard:9x7:20"}, {"approve", true},
            {"options", {{"std_dev_method", "covariance"}}}};
  }
  fs::path dir_;
  ServeOptions options_;
};

TEST(ServiceEndpointTest, OnlyLoopbackAndIpcAreBound) {
  for (const char* ok : {"tcp://127.0.0.1:5555", "tcp://localhost:1", "tcp://[::1]:65535", "tcp://127.1.2.3:80",
                         "ipc:///tmp/flexvi.sock"})
    EXPECT_NO_THROW(RequireLocalEndpoint(ok)) << ok;
  for (const char* bad : {"tcp://*:5555", "tcp://0.0.0.0:5555", "tcp://192.168.1.4:5555", "tcp://eth0:5555",
                          "tcp://127.0.0.1.evil.com:5555", "tcp://127.0.0.1:0", "tcp://127.0.0.1:70000",
                          "tcp://127.0.0.1", "pgm://x", "ipc://", ""}) {
    try {
      RequireLocalEndpoint(bad);
      ADD_FAILURE() << "bound " << bad;
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    }
  }
  try {
    RequireLocalEndpoint("tcp://0.0.0.0:5555");
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not a loopback address"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("CURVE"), std::string::npos) << e.what();
  }
}

TEST_F(ServiceTest, HostileRequestsGetAnErrorReplyAndTheServiceGoesOn) {
  Service s(options_);
  const std::string big(2 << 20, ' ');
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "not JSON"},
      {"{\"version\":1,\"op\":", "not JSON"},
      {"\xff\xfe", "not JSON"},
      {"[1,2]", "must be a JSON object"},
      {"{\"op\":\"ping\"}", "'version' is missing"},
      {"{\"version\":2,\"op\":\"ping\"}", "protocol version 2 is not served"},
      {"{\"version\":\"1\",\"op\":\"ping\"}", "protocol version \"1\" is not served"},
      {"{\"version\":1}", "'op' is missing"},
      {"{\"version\":1,\"op\":7}", "'op' must be a string"},
      {"{\"version\":1,\"op\":\"format_disk\"}", "unknown op 'format_disk'"},
      {"{\"version\":1,\"op\":\"job\",\"job\":\"1\"}", "'job' must be an integer"},
      {"{\"version\":1,\"op\":\"job\",\"job\":42}", "no job 42"},
      {"{\"version\":1,\"op\":\"current\",\"device\":[]}", "'device' must be a string"},
      {"{\"version\":1,\"op\":\"current\",\"device\":\"cam9\"}", "no device 'cam9' in the registry: it holds no device yet"},
      {"{\"version\":1,\"op\":\"approve\",\"device\":\"cam9\",\"calibration\":3}", "no device 'cam9' in the registry"},
      {"{\"version\":1,\"op\":\"calibrate\",\"kind\":\"lidar\",\"device\":\"d\"}", "unknown kind 'lidar'"},
      {"{\"version\":1,\"op\":\"calibrate\",\"kind\":\"stereo\",\"device\":\"d\"}", "'pattern' is missing"},
      {"{\"version\":1,\"op\":\"calibrate\",\"kind\":\"stereo\",\"device\":\"d\",\"pattern\":\"chessboard:9x7:20\"}",
       "give either 'left' and 'right'"},
      {"{\"version\":1,\"op\":\"calibrate\",\"kind\":\"stereo\",\"device\":\"d\",\"pattern\":\"chessboard:9x7:20\","
       "\"left\":\"" + P("root") + "/l*.png\"}",
       "'right' is missing"},
      {"{\"version\":1,\"op\":\"calibrate\",\"kind\":\"stereo\",\"device\":\"d\",\"pattern\":\"chessboard:9x7:20\","
       "\"pairs\":[[\"" + P("root") + "/a.png\"]]}",
       "every element of 'pairs' must be [left, right]"},
      {"{\"version\":1,\"op\":\"calibrate\",\"kind\":\"stereo\",\"device\":\"d\",\"pattern\":\"chessboard:9x7:20\","
       "\"pairs\":[[\"" + P("root") + "/a.png\",\"/etc/passwd\"]]}",
       "outside the service's image roots"},
      {"{\"version\":1,\"op\":\"calibrate\",\"kind\":\"stereo\",\"device\":\"d\",\"pattern\":\"chessboard:9x7:20\","
       "\"left\":\"" + P("root") + "/l*.png\",\"right\":\"" + P("root") + "/r*.png\",\"options\":{\"fix_intrinsics\":true}}",
       "fix_intrinsics needs 'left_camera' and 'right_camera'"},
      {"{\"version\":1,\"op\":\"calibrate\",\"kind\":\"stereo\",\"device\":\"d\",\"pattern\":\"chessboard:9x7:20\","
       "\"left\":\"" + P("root") + "/l*.png\",\"right\":\"" + P("root") + "/r*.png\",\"options\":{\"outliers\":\"precision\"}}",
       "unknown option 'outliers' for kind stereo"},
      {"{\"version\":1,\"op\":\"calibrate\",\"kind\":\"handeye\",\"device\":\"d\",\"images\":\"" + P("root") +
           "/*.png\",\"pattern\":\"chessboard:9x7:20\"}",
       "image input needs 'camera'"},
      {"{\"version\":1,\"op\":\"calibrate\",\"kind\":\"handeye\",\"device\":\"d\",\"images\":\"" + P("root") +
           "/*.png\",\"pattern\":\"chessboard:9x7:20\",\"camera\":\"/etc/cam.yaml\",\"robot_poses\":{}}",
       "camera '/etc/cam.yaml' is outside the service's image roots"},
      {"{\"version\":1,\"op\":\"calibrate\",\"kind\":\"handeye\",\"device\":\"d\",\"poses\":{},"
       "\"options\":{\"outliers\":\"some\"}}",
       "option 'outliers' must be one of none, precision"},
      {"{\"version\":1,\"op\":\"calibrate\",\"kind\":\"camera\",\"device\":\"d\",\"images\":\"" + P("root") +
           "/*.png\",\"pattern\":\"chessboard:9x7\"}",
       "chessboard:9x7"},
      {"{\"version\":1,\"op\":\"calibrate\",\"kind\":\"camera\",\"device\":\"d\",\"images\":\"/etc/*.png\","
       "\"pattern\":\"chessboard:9x7:20\"}",
       "outside the service's image roots"},
      {"{\"version\":1,\"op\":\"calibrate\",\"kind\":\"camera\",\"device\":\"d\",\"images\":\"" + P("root") +
           "/../outside/*.png\",\"pattern\":\"chessboard:9x7:20\"}",
       "must not hold '..'"},
      {"{\"version\":1,\"op\":\"calibrate\",\"kind\":\"camera\",\"device\":\"d\",\"images\":\"set/*.png\","
       "\"pattern\":\"chessboard:9x7:20\"}",
       "absolute path"},
      {"{\"version\":1,\"op\":\"calibrate\",\"kind\":\"camera\",\"device\":\"d\",\"images\":\"" + P("root") +
           "/*.png\",\"pattern\":\"chessboard:9x7:20\",\"options\":{\"rational\":1}}",
       "option 'rational' must be true or false"},
      {"{\"version\":1,\"op\":\"calibrate\",\"kind\":\"camera\",\"device\":\"d\",\"images\":\"" + P("root") +
           "/*.png\",\"pattern\":\"chessboard:9x7:20\",\"options\":{\"rm_rf\":true}}",
       "unknown option 'rm_rf' for kind camera"},
      {"{\"version\":1,\"op\":\"calibrate\",\"kind\":\"camera\",\"device\":\"d\",\"images\":\"" + P("root") +
           "/*.png\",\"pattern\":\"chessboard:9x7:20\",\"options\":{\"bootstrap_samples\":-5}}",
       "option 'bootstrap_samples' must be between 10 and 100000"},
      {"{\"version\":1,\"op\":\"calibrate\",\"kind\":\"camera\",\"device\":\"\",\"images\":\"x\"}",
       "'device' is empty"},
      {"{\"version\":1,\"op\":\"calibrate\",\"kind\":\"handeye\",\"device\":\"d\",\"poses\":5}",
       "'poses' must be a file path or the pose JSON"},
      {"{\"version\":1,\"op\":\"export\",\"device\":\"d\",\"format\":\"xml\"}", "no device 'd' in the registry"},
      {big, "over the limit of 1048576"},
  };
  for (const auto& [request, expected] : cases) {
    std::string op;
    bool ok = true;
    const json reply = json::parse(s.Handle(request, &op, &ok));
    EXPECT_FALSE(ok);
    EXPECT_EQ(reply["ok"], false) << request.substr(0, 200);
    ASSERT_TRUE(reply["error"].is_string()) << request.substr(0, 200);
    const std::string error = reply["error"].get<std::string>();
    EXPECT_NE(error.find(expected), std::string::npos) << request.substr(0, 200) << " -> " << error;
    EXPECT_EQ(error.find('\n'), std::string::npos) << error;
  }
  const json pong = Call(s, {{"version", 1}, {"op", "ping"}, {"id", "p1"}});
  EXPECT_EQ(pong["ok"], true);
  EXPECT_EQ(pong["version"], kProtocolVersion);
  EXPECT_EQ(pong["id"], "p1");
  // Nothing was queued by the refused requests.
  EXPECT_EQ(pong["jobs_queued"], 0);
  EXPECT_FALSE(s.registry().Job(1).has_value());
}

TEST_F(ServiceTest, CameraJobRecoversTheRenderedCameraAndIsAVersion) {
  Render("set", 12);
  options_.workers = 1;
  Service s(options_);
  const json submitted = Call(s, CameraRequest(P("root/set") + "/*.png"));
  ASSERT_EQ(submitted["ok"], true) << submitted;
  EXPECT_EQ(submitted["state"], "queued");
  // A ping is answered at once while the job runs.
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(Call(s, {{"version", 1}, {"op", "ping"}})["ok"], true);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.5);
  const json job = Wait(s, submitted["job"]);
  ASSERT_EQ(job["state"], "done") << job;
  const json& c = job["calibration"];
  EXPECT_EQ(c["current"], true);  // approve: true
  EXPECT_EQ(c["device"], "cell1/cam1");
  EXPECT_EQ(c["tool_version"], ToolVersion());
  const Camera truth = ExampleCamera();
  const json& k = c["result"]["camera_matrix"];
  const json& sd = c["uncertainty"]["std_dev"];
  EXPECT_EQ(sd, c["result"]["std_dev"]);
  const std::vector<std::pair<std::string, double>> estimated = {
      {"fx", k[0][0]}, {"fy", k[1][1]}, {"cx", k[0][2]}, {"cy", k[1][2]}};
  for (int i = 0; i < 4; ++i) {
    const auto& [name, value] = estimated[i];
    const double error = value - truth.params()[i];
    EXPECT_LT(std::abs(error), 5.0) << name;
    ASSERT_TRUE(sd[name].is_number()) << sd;
    EXPECT_LT(std::abs(error), 6 * sd[name].get<double>()) << name << " std dev " << sd[name];
  }
  EXPECT_LT(c["result"]["rms"].get<double>(), 0.2);
  EXPECT_EQ(c["result"]["views_used"].size(), 12u);
  EXPECT_EQ(c["options"]["std_dev_method"], "covariance");
  // Inputs: every image with its content hash.
  const auto files = ExpandImageSet(P("root/set") + "/*.png");
  ASSERT_EQ(c["inputs"].size(), files.size());
  const std::string bytes = ReadFile(files[3]);
  EXPECT_EQ(c["inputs"][3]["path"], files[3]);
  EXPECT_EQ(c["inputs"][3]["fnv1a64"], HexString(Fnv1a64(bytes.data(), bytes.size())));
  // current, history, export: the same version.
  const json current = Call(s, {{"version", 1}, {"op", "current"}, {"device", "cell1/cam1"}});
  EXPECT_EQ(current["calibration"]["version"], c["version"]);
  const json history = Call(s, {{"version", 1}, {"op", "history"}, {"device", "cell1/cam1"}});
  ASSERT_EQ(history["versions"].size(), 1u);
  const json yaml = Call(s, {{"version", 1}, {"op", "export"}, {"device", "cell1/cam1"}, {"format", "opencv"}});
  ASSERT_EQ(yaml["ok"], true) << yaml;
  const Camera exported = ParseOpenCVCamera(yaml["text"].get<std::string>(), "export");
  EXPECT_NEAR(exported.fx(), k[0][0].get<double>(), 1e-6 * exported.fx());
  EXPECT_EQ(exported.width(), 1360);
  const json ros = Call(s, {{"version", 1}, {"op", "export"}, {"device", "cell1/cam1"}, {"format", "ros"}});
  EXPECT_NE(ros["text"].get<std::string>().find("camera_name: cell1/cam1"), std::string::npos) << ros["text"];
  EXPECT_NE(ros["text"].get<std::string>().find("plumb_bob"), std::string::npos);
}

TEST_F(ServiceTest, ALinkOutOfTheRootIsRefusedWhenTheJobRuns) {
  SynthSetOptions o;
  o.num_views = 3;
  WriteSyntheticCameraSet(P("outside/set"), ExampleCamera(), Pattern::Parse("chessboard:9x7:20"), o);
  fs::create_directory_symlink(P("outside/set"), P("root/link"));
  Service s(options_);
  const json submitted = Call(s, CameraRequest(P("root/link") + "/*.png"));
  ASSERT_EQ(submitted["ok"], true) << submitted;  // lexically inside
  const json job = Wait(s, submitted["job"]);
  EXPECT_EQ(job["state"], "failed");
  EXPECT_NE(job["error"].get<std::string>().find("matches no image files inside the service's image roots"),
            std::string::npos)
      << job;
}

TEST_F(ServiceTest, HandEyeJobRecoversXAndApproveMovesCurrent) {
  SynthHandEyeOptions o;
  o.num_poses = 15;
  const SynthHandEyeSet set = MakeSyntheticHandEye(o);
  const json poses = json::parse(PoseSetToJson(set.poses));
  Service s(options_);
  json request = {{"version", 1}, {"op", "calibrate"}, {"kind", "handeye"}, {"device", "cell1/arm"},
                  {"poses", poses}, {"options", {{"method", "park"}, {"bootstrap", 30}}}};
  const json first = Wait(s, Call(s, request)["job"]);
  ASSERT_EQ(first["state"], "done") << first;
  const json& r = first["calibration"]["result"];
  ASSERT_TRUE(r.contains("T_flange_camera")) << r;
  const Eigen::Vector3d t(r["translation"][0], r["translation"][1], r["translation"][2]);
  EXPECT_LT((t - set.T_flange_camera.translation()).norm(), 2.0) << t.transpose();
  EXPECT_EQ(first["calibration"]["current"], false);  // not approved
  ASSERT_TRUE(first["calibration"]["uncertainty"]["std_dev"].is_object()) << first["calibration"]["uncertainty"];
  EXPECT_EQ(first["calibration"]["uncertainty"]["std_dev"]["translation"].size(), 3u);
  // A second version, then approve the first, then the second.
  request["options"]["method"] = "tsai";
  const json second = Wait(s, Call(s, request)["job"]);
  ASSERT_EQ(second["state"], "done") << second;
  const int64_t v1 = first["calibration"]["version"], v2 = second["calibration"]["version"];
  EXPECT_NE(v1, v2);
  EXPECT_EQ(Call(s, {{"version", 1}, {"op", "approve"}, {"device", "cell1/arm"}, {"calibration", v1}})["ok"], true);
  EXPECT_EQ(Call(s, {{"version", 1}, {"op", "current"}, {"device", "cell1/arm"}})["calibration"]["version"], v1);
  EXPECT_EQ(Call(s, {{"version", 1}, {"op", "approve"}, {"device", "cell1/arm"}, {"calibration", v2}})["ok"], true);
  const json history = Call(s, {{"version", 1}, {"op", "history"}, {"device", "cell1/arm"}});
  ASSERT_EQ(history["versions"].size(), 2u);
  EXPECT_EQ(history["current"], v2);
  EXPECT_EQ(history["versions"][0]["options"]["method"], "park");
  EXPECT_EQ(history["versions"][1]["options"]["method"], "tsai");
  const json wrong = Call(s, {{"version", 1}, {"op", "export"}, {"device", "cell1/arm"}, {"format", "ros"}});
  EXPECT_NE(wrong["error"].get<std::string>().find("format ros is for camera and stereo calibrations"),
            std::string::npos)
      << wrong;
  // The hand-eye YAML (the command line's -o file) of the current version.
  const json yaml = Call(s, {{"version", 1}, {"op", "export"}, {"device", "cell1/arm"}, {"format", "opencv"}});
  ASSERT_EQ(yaml["ok"], true) << yaml;
  EXPECT_NE(yaml["text"].get<std::string>().find("T_flange_camera"), std::string::npos) << yaml;
  EXPECT_NE(yaml["text"].get<std::string>().find("method: tsai"), std::string::npos) << yaml;
  const json exported = Call(s, {{"version", 1}, {"op", "export"}, {"device", "cell1/arm"}, {"format", "json"}});
  EXPECT_EQ(json::parse(exported["text"].get<std::string>())["version"], v2);
  // Too few poses: failed, with the library's text.
  request["poses"] = json::parse(PoseSetToJson(PoseSet{{set.poses.T_base_flange[0], set.poses.T_base_flange[1]},
                                                       {set.poses.T_camera_target[0], set.poses.T_camera_target[1]},
                                                       "mm", ""}));
  const json failed = Wait(s, Call(s, request)["job"]);
  EXPECT_EQ(failed["state"], "failed") << failed;
  EXPECT_NE(failed["error"].get<std::string>().find("3"), std::string::npos) << failed;
}

TEST_F(ServiceTest, CancelAQueuedJobAndARestartReportsUnfinishedJobsInterrupted) {
  Render("set", 6);
  options_.workers = 1;
  int64_t queued_at_stop = 0;
  {
    Service s(options_);
    const int64_t a = Call(s, CameraRequest(P("root/set") + "/*.png"))["job"];
    const int64_t b = Call(s, CameraRequest(P("root/set") + "/*.png"))["job"];
    queued_at_stop = Call(s, CameraRequest(P("root/set") + "/*.png"))["job"];
    const json cancelled = Call(s, {{"version", 1}, {"op", "cancel"}, {"job", b}});
    EXPECT_EQ(cancelled["ok"], true) << cancelled;
    EXPECT_EQ(Wait(s, a)["state"], "done");
    EXPECT_EQ(Call(s, {{"version", 1}, {"op", "job"}, {"job", b}})["state"], "cancelled");
    const json again = Call(s, {{"version", 1}, {"op", "cancel"}, {"job", a}});
    EXPECT_NE(again["error"].get<std::string>().find("is done"), std::string::npos) << again;
    // Keep the worker busy so that the third job is still queued or running at the stop.
    Call(s, {{"version", 1}, {"op", "cancel"}, {"job", queued_at_stop}});
  }
  {
    // A third job left queued by a stopped service.
    Registry r(options_.db);
    const int64_t left = r.AddJob("camera", "cell1/cam1", CameraRequest(P("root/set") + "/*.png").dump());
    r.SetJobState(left, kJobRunning);
    queued_at_stop = left;
  }
  Service s(options_);
  EXPECT_EQ(s.interrupted_at_start(), 1);
  const json j = Call(s, {{"version", 1}, {"op", "job"}, {"job", queued_at_stop}});
  EXPECT_EQ(j["state"], "interrupted") << j;
  EXPECT_EQ(Call(s, {{"version", 1}, {"op", "history"}, {"device", "cell1/cam1"}})["versions"].size(), 1u);
  EXPECT_EQ(s.registry().IntegrityCheck(), "ok");
}

// A job that runs until it is stopped: 100,000 bootstrap resamples (minutes of work).
json LongJob(const json& request) {
  json r = request;
  r["options"] = {{"bootstrap_samples", 100000}};
  return r;
}

// Polls until the job reports bootstrap progress (at most 120 s).
json WaitForBootstrap(Service& s, int64_t job) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  for (;;) {
    json r = json::parse(s.Handle(json{{"version", 1}, {"op", "job"}, {"job", job}}.dump()));
    if (r.contains("progress") && r["progress"]["stage"] == "bootstrap" && r["progress"]["done"] > 0) return r;
    if (std::chrono::steady_clock::now() > deadline) return r;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

TEST_F(ServiceTest, CancelStopsARunningJobInTheMiddleOfItsSolve) {
  Render("set", 6);
  Service s(options_);
  const json submitted = Call(s, LongJob(CameraRequest(P("root/set") + "/*.png")));
  ASSERT_EQ(submitted["ok"], true) << submitted;
  const int64_t job = submitted["job"];
  const json before = WaitForBootstrap(s, job);
  ASSERT_TRUE(before.contains("progress") && before["progress"].is_object()) << before;
  ASSERT_EQ(before["progress"]["stage"], "bootstrap") << before;
  EXPECT_EQ(before["progress"]["total"], 100000) << before;
  const json reply = Call(s, {{"version", 1}, {"op", "cancel"}, {"job", job}});
  EXPECT_EQ(reply["cancel_requested"], true) << reply;
  // Polled to the end, keeping the last progress seen: a finished job's reply need not
  // carry progress any more (the live entry goes with the job).
  json after, last_progress = before["progress"];
  for (const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(240);;) {
    after = Call(s, {{"version", 1}, {"op", "job"}, {"job", job}});
    if (after.contains("progress") && after["progress"].is_object()) last_progress = after["progress"];
    const std::string state = after.value("state", "");
    if ((state != "queued" && state != "running") || std::chrono::steady_clock::now() > deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_EQ(after["state"], "cancelled") << after;
  EXPECT_EQ(after.count("error"), 0u) << after;
  // Stopped inside the bootstrap (not after its 100,000 resamples), and nothing filed.
  EXPECT_EQ(last_progress["stage"], "bootstrap") << last_progress;
  EXPECT_LT(last_progress["done"].get<int>(), 100000) << last_progress;
  EXPECT_TRUE(Call(s, {{"version", 1}, {"op", "history"}, {"device", "cell1/cam1"}})["versions"].empty());
}

TEST_F(ServiceTest, ShutdownLetsShortJobsFinishAndInterruptsTheRest) {
  Render("set", 6);
  options_.workers = 1;
  {
    Service s(options_);
    const int64_t quick = Call(s, CameraRequest(P("root/set") + "/*.png"))["job"];
    const ShutdownSummary summary = s.Shutdown(240);
    EXPECT_EQ(summary.finished + summary.interrupted_queued, 1) << summary.finished;
    EXPECT_EQ(summary.interrupted_running, 0);
    const std::string state = s.registry().Job(quick)->state;
    // Queued at the stop (not yet taken by the worker) or finished in the grace period.
    EXPECT_TRUE(state == kJobDone ? summary.finished == 1 : state == kJobInterrupted) << state;
  }
  Service s(options_);
  const int64_t running = Call(s, LongJob(CameraRequest(P("root/set") + "/*.png")))["job"];
  const int64_t queued = Call(s, CameraRequest(P("root/set") + "/*.png"))["job"];
  ASSERT_EQ(WaitForBootstrap(s, running)["progress"]["stage"], "bootstrap");
  const ShutdownSummary summary = s.Shutdown(0.2);
  EXPECT_EQ(summary.interrupted_running, 1);
  EXPECT_EQ(summary.interrupted_queued, 1);
  EXPECT_EQ(s.registry().Job(running)->state, kJobInterrupted);
  EXPECT_EQ(s.registry().Job(queued)->state, kJobInterrupted);
  const json refused = Call(s, CameraRequest(P("root/set") + "/*.png"));
  EXPECT_NE(refused["error"].get<std::string>().find("shutting down"), std::string::npos) << refused;
}

TEST_F(ServiceTest, OneClientsJobsAreLimitedWithABusyReplyOthersAreNot) {
  Render("set", 6);
  options_.workers = 1;
  options_.max_client_jobs = 2;
  options_.busy_retry_ms = 250;
  Service s(options_);
  const std::string request = LongJob(CameraRequest(P("root/set") + "/*.png")).dump();
  std::vector<int64_t> jobs;
  for (int i = 0; i < 2; ++i) jobs.push_back(json::parse(s.Handle(request, nullptr, nullptr, "flood"))["job"]);
  bool busy = false;
  const json third = json::parse(s.Handle(request, nullptr, nullptr, "flood", &busy));
  EXPECT_TRUE(busy);
  EXPECT_EQ(third["ok"], false) << third;
  EXPECT_EQ(third["busy"], true) << third;
  EXPECT_EQ(third["retry_after_ms"], 250) << third;
  EXPECT_EQ(third["error"].get<std::string>().rfind("busy: this client has 2 calibrations queued or running", 0), 0u)
      << third;
  const json other = json::parse(s.Handle(request, nullptr, nullptr, "other", &busy));
  EXPECT_FALSE(busy);
  EXPECT_EQ(other["ok"], true) << other;
  jobs.push_back(other["job"]);
  // Cancelling one of the first client's frees its place.
  Call(s, {{"version", 1}, {"op", "cancel"}, {"job", jobs[1]}});
  EXPECT_EQ(Wait(s, jobs[1])["state"], "cancelled");
  const json again = json::parse(s.Handle(request, nullptr, nullptr, "flood", &busy));
  EXPECT_EQ(again["ok"], true) << again;
  jobs.push_back(again["job"]);
  for (const int64_t j : jobs) Call(s, {{"version", 1}, {"op", "cancel"}, {"job", j}});
}

// The command line's `flexvi ARGS... --json`: its JSON object (the test fails when it fails).
json CommandLineJson(const std::vector<std::string>& args, const std::string& dir) {
  std::vector<std::string> argv = {FLEXVI_BIN};
  argv.insert(argv.end(), args.begin(), args.end());
  argv.push_back("--json");
  const ProgramRun run = RunProgram(argv, "", dir + "/cli.json", dir + "/cli.err");
  EXPECT_TRUE(run.Succeeded()) << ReadFile(dir + "/cli.err");
  if (!run.Succeeded()) return json::object();
  return json::parse(ReadFile(dir + "/cli.json"));
}

// Every field of the job's result is the command line's; the command line has only the
// report's data besides (AddStereoReportData: report_*, neighbour_distances;
// AddHandEyeReportData: report_kind, movement_axes).
void ExpectTheCommandLinesResult(const json& job, const json& cli) {
  ASSERT_TRUE(job.is_object() && cli.is_object());
  for (const auto& [key, value] : job.items()) {
    if (key == "images_left_out") continue;  // the service's: the CLI prints these on stderr
    ASSERT_TRUE(cli.contains(key)) << key;
    EXPECT_EQ(value, cli[key]) << key;
  }
  for (const auto& [key, value] : cli.items())
    if (!job.contains(key))
      EXPECT_TRUE(key.rfind("report", 0) == 0 || key == "movement_axes" || key == "neighbour_distances")
          << key << " is in the CLI's JSON alone";
}

double AngleDegBetween(const Rigid3& a, const Rigid3& b) { return (a.Inverse() * b).AxisAngle().norm() * 180 / M_PI; }

Rigid3 RigidFromJson(const json& m) {
  Eigen::Matrix4d x;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) x(i, j) = m[i][j].get<double>();
  return Rigid3::FromMatrix(x);
}

TEST_F(ServiceTest, StereoJobIsTheCommandLinesCalibrationAndRecoversTheRig) {
  // A rig rendered from known cameras and T_right_left: the board in full view of both.
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  const Camera left = ExampleCamera();
  const Camera right(1360, 1024, DistortionModel::kOpenCV5,
                     {2590.0, 2589.0, 672.0, 515.0, -0.12, 0.3, -0.0004, 0.0006, -0.8, 0, 0, 0});
  const Rigid3 T_right_left = Rigid3::FromAxisAngle(Eigen::Vector3d(0.01, -0.06, 0.004), Eigen::Vector3d(-80, 1.5, 2));
  const TargetRenderer render_left(left, pattern), render_right(right, pattern);
  fs::create_directories(dir_ / "root/rig");
  int n = 0;
  for (const Rigid3& pose : RandomTargetPoses(left, pattern, 60, 11)) {
    bool inside = true;
    for (const auto& p : render_right.TruePoints(T_right_left * pose))
      inside = inside && p.x() > 20 && p.y() > 20 && p.x() < right.width() - 20 && p.y() < right.height() - 20;
    if (!inside) continue;
    char name[64];
    std::snprintf(name, sizeof(name), "%03d.png", n);
    cv::imwrite(P("root/rig/left_") + name, render_left.Render(pose, 0.7, 2.0, 100 + n));
    cv::imwrite(P("root/rig/right_") + name, render_right.Render(T_right_left * pose, 0.7, 2.0, 200 + n));
    if (++n == 12) break;
  }
  ASSERT_EQ(n, 12);
  Service s(options_);
  json request = {{"version", 1}, {"op", "calibrate"}, {"kind", "stereo"}, {"device", "cell1/rig"},
                  {"left", P("root/rig") + "/left_*.png"}, {"right", P("root/rig") + "/right_*.png"},
                  {"pattern", "chessboard:9x7:20"}, {"approve", true},
                  {"options", {{"std_dev_method", "covariance"}}}};
  const json job = Wait(s, Call(s, request)["job"]);
  ASSERT_EQ(job["state"], "done") << job;
  const json& c = job["calibration"];
  EXPECT_EQ(c["kind"], "stereo");
  EXPECT_EQ(c["current"], true);
  EXPECT_EQ(c["inputs"].size(), 24u);
  EXPECT_EQ(c["options"]["std_dev_method"], "covariance");
  const json& r = c["result"];
  // The truth.
  EXPECT_EQ(r["pairs_used"], 12);
  EXPECT_LT(r["rms"].get<double>(), 0.2);
  const Eigen::Vector3d t(r["T"][0], r["T"][1], r["T"][2]);
  EXPECT_LT((t - T_right_left.translation()).norm(), 0.5) << t.transpose();
  Eigen::Matrix3d R;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R(i, j) = r["R"][i][j];
  EXPECT_LT(Eigen::AngleAxisd(R.transpose() * T_right_left.RotationMatrix()).angle() * 180 / M_PI, 0.05);
  EXPECT_NEAR(r["M1"][0][0].get<double>(), left.fx(), 5.0);
  EXPECT_NEAR(r["M2"][0][0].get<double>(), right.fx(), 5.0);
  ASSERT_TRUE(c["uncertainty"]["std_dev"]["M1_D1"]["fx"].is_number()) << c["uncertainty"];
  // The command line on the same images, with the same settings.
  const json cli = CommandLineJson({"calibrate", "stereo", "--pattern", "chessboard:9x7:20", "--left",
                                    P("root/rig") + "/left_*.png", "--right", P("root/rig") + "/right_*.png", "-o",
                                    P("cli_stereo.yaml"), "--ros-left", P("cli_left.yaml"), "--ros-right",
                                    P("cli_right.yaml"), "--std-dev-method", "covariance", "--no-cache", "--threads",
                                    "1"},
                                   dir_.string());
  ExpectTheCommandLinesResult(r, cli);
  // Export: the command line's three files, byte for byte.
  auto exported = [&](const json& extra) {
    json e = {{"version", 1}, {"op", "export"}, {"device", "cell1/rig"}};
    e.update(extra);
    const json reply = Call(s, e);
    EXPECT_EQ(reply["ok"], true) << reply;
    return reply.value("text", std::string());
  };
  EXPECT_EQ(exported({{"format", "opencv"}}), ReadFile(P("cli_stereo.yaml")));
  EXPECT_EQ(exported({{"format", "ros"}, {"camera", "left"}}), ReadFile(P("cli_left.yaml")));
  EXPECT_EQ(exported({{"format", "ros"}, {"camera", "right"}}), ReadFile(P("cli_right.yaml")));
  const json no_camera = Call(s, {{"version", 1}, {"op", "export"}, {"device", "cell1/rig"}, {"format", "ros"}});
  EXPECT_NE(no_camera.value("error", "").find("give 'camera'"), std::string::npos) << no_camera;
  // The same rig from a pairs list given inline: the same numbers; history has both.
  json pairs = json::array();
  for (int i = 0; i < n; ++i) {
    char name[64];
    std::snprintf(name, sizeof(name), "%03d.png", i);
    pairs.push_back({P("root/rig/left_") + name, P("root/rig/right_") + name});
  }
  request.erase("left");
  request.erase("right");
  request["pairs"] = pairs;
  request["approve"] = false;
  const json second = Wait(s, Call(s, request)["job"]);
  ASSERT_EQ(second["state"], "done") << second;
  EXPECT_EQ(second["calibration"]["result"]["T"], r["T"]);
  EXPECT_EQ(second["calibration"]["result"]["M2"], r["M2"]);
  const json history = Call(s, {{"version", 1}, {"op", "history"}, {"device", "cell1/rig"}});
  ASSERT_EQ(history["versions"].size(), 2u);
  EXPECT_EQ(history["current"], c["version"]);
  EXPECT_EQ(Call(s, {{"version", 1}, {"op", "approve"}, {"device", "cell1/rig"},
                     {"calibration", second["calibration"]["version"]}})["ok"],
            true);
  EXPECT_EQ(Call(s, {{"version", 1}, {"op", "current"}, {"device", "cell1/rig"}})["calibration"]["version"],
            second["calibration"]["version"]);
}

TEST_F(ServiceTest, HandEyeFromImagesWithOutlierEliminationIsTheCommandLinesAndRecoversX) {
  // A camera on the flange sees a board fixed in the base; the images are rendered.
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  const Camera camera = ExampleCamera();
  SynthHandEyeOptions so;
  so.num_poses = 14;
  so.rotation_noise_deg = 0;
  so.translation_noise = 0;
  so.camera_distance = 700;
  so.max_rotation_deg = 15;
  so.max_translation = 40;
  const SynthHandEyeSet set = MakeSyntheticHandEye(so);
  const TargetRenderer renderer(camera, pattern);
  fs::create_directories(dir_ / "root/he");
  json robot = json::array();
  for (int i = 0; i < so.num_poses; ++i) {
    const Rigid3 V = (set.poses.T_base_flange[i] * set.T_flange_camera).Inverse() * set.T_base_target;
    char name[64];
    std::snprintf(name, sizeof(name), "img_%02d.png", i);
    cv::imwrite(P("root/he/") + name, renderer.Render(V, 0.7, 2.0, 300 + i));
    robot.push_back({{"T_base_flange", MatrixJson(set.poses.T_base_flange[i].Matrix())}});
  }
  WriteFileAtomically(P("root/he/cam.yaml"), CameraToOpenCVYaml(camera));
  const json robot_doc = {{"units", "mm"}, {"poses", robot}};
  WriteFileAtomically(P("root/he/robot.json"), robot_doc.dump());
  Service s(options_);
  const json request = {{"version", 1},
                        {"op", "calibrate"},
                        {"kind", "handeye"},
                        {"device", "cell1/arm"},
                        {"images", P("root/he") + "/img_*.png"},
                        {"pattern", "chessboard:9x7:20"},
                        {"camera", P("root/he/cam.yaml")},
                        {"robot_poses", robot_doc},
                        {"options", {{"method", "park"}, {"outliers", "precision"}, {"bootstrap", 30}}}};
  const json job = Wait(s, Call(s, request)["job"]);
  ASSERT_EQ(job["state"], "done") << job;
  const json& c = job["calibration"];
  const json& r = c["result"];
  EXPECT_EQ(c["options"]["outliers"], "precision");
  EXPECT_EQ(c["inputs"].size(), 2u + so.num_poses);  // camera, robot poses (inline), images
  ASSERT_TRUE(r.contains("outlier_elimination")) << r;
  const Rigid3 X = RigidFromJson(r["T_flange_camera"]);
  const double shift = (X.translation() - set.T_flange_camera.translation()).norm();
  const double angle = AngleDegBetween(X, set.T_flange_camera);
  std::printf("hand-eye from %d rendered images, precision elimination (%zu movements kept): X off by %.3f mm, "
              "%.4f deg\n",
              so.num_poses, r["outlier_elimination"]["movements_kept"].size(), shift, angle);
  EXPECT_LT(shift, 1.0);
  EXPECT_LT(angle, 0.1);
  EXPECT_GE(r["outlier_elimination"]["movements_kept"].size(), 3u);
  // The command line on the same files: the same JSON; its -o file is the export.
  const json cli = CommandLineJson({"calibrate", "handeye", "--images", P("root/he") + "/img_*.png", "--pattern",
                                    "chessboard:9x7:20", "--camera", P("root/he/cam.yaml"), "--robot-poses",
                                    P("root/he/robot.json"), "--method", "park", "--outliers", "precision",
                                    "--bootstrap", "30", "-o", P("cli_he.yaml"), "--no-cache", "--threads", "1"},
                                   dir_.string());
  ExpectTheCommandLinesResult(r, cli);
  const json yaml = Call(s, {{"version", 1}, {"op", "export"}, {"device", "cell1/arm"},
                             {"calibration", c["version"]}, {"format", "opencv"}});
  EXPECT_EQ(yaml.value("text", ""), ReadFile(P("cli_he.yaml")));
}

TEST_F(ServiceTest, ADatabaseMadeReadOnlyWhileServingGivesErrorRepliesAndTheServiceStaysUp) {
  Render("set", 6);
  options_.workers = 1;
  Service s(options_);
  const json first = Wait(s, Call(s, CameraRequest(P("root/set") + "/*.png"))["job"]);
  ASSERT_EQ(first["state"], "done") << first;
  // A job running when the database turns read-only: its result cannot be filed.
  const json running = Call(s, LongJob(CameraRequest(P("root/set") + "/*.png")));
  ASSERT_EQ(running["ok"], true) << running;
  ASSERT_EQ(WaitForBootstrap(s, running["job"])["progress"]["stage"], "bootstrap");
  s.registry().SetQueryOnly(true);
  const json refused = Call(s, CameraRequest(P("root/set") + "/*.png"));
  EXPECT_EQ(refused["ok"], false) << refused;
  EXPECT_NE(refused.value("error", "").find("is read-only"), std::string::npos) << refused;
  EXPECT_EQ(refused.value("error", "").find('\n'), std::string::npos) << refused;
  const json approve = Call(s, {{"version", 1}, {"op", "approve"}, {"device", "cell1/cam1"},
                                {"calibration", first["calibration"]["version"]}});
  EXPECT_NE(approve.value("error", "").find("is read-only"), std::string::npos) << approve;
  Call(s, {{"version", 1}, {"op", "cancel"}, {"job", running["job"]}});
  const json stopped = Wait(s, running["job"]);
  EXPECT_EQ(stopped["state"], "failed") << stopped;
  EXPECT_NE(stopped.value("error", "").find("the registry could not record it"), std::string::npos) << stopped;
  // Reads go on: ping, job, current, history, export.
  EXPECT_EQ(Call(s, {{"version", 1}, {"op", "ping"}})["ok"], true);
  EXPECT_EQ(Call(s, {{"version", 1}, {"op", "current"}, {"device", "cell1/cam1"}})["calibration"]["version"],
            first["calibration"]["version"]);
  EXPECT_EQ(Call(s, {{"version", 1}, {"op", "history"}, {"device", "cell1/cam1"}})["versions"].size(), 1u);
  EXPECT_EQ(Call(s, {{"version", 1}, {"op", "export"}, {"device", "cell1/cam1"}, {"format", "ros"}})["ok"], true);
  // Writable again: served as before, and the file is sound.
  s.registry().SetQueryOnly(false);
  const json again = Wait(s, Call(s, CameraRequest(P("root/set") + "/*.png"))["job"]);
  EXPECT_EQ(again["state"], "done") << again;
  EXPECT_EQ(s.registry().IntegrityCheck(), "ok");
}

TEST_F(ServiceTest, CurveKeysAreWrittenOnceSecretOnlyForTheOwnerAndRead) {
  ASSERT_TRUE(CurveAvailable()) << "Debian's libzmq5 has CURVE (libsodium)";
  const CurveKeyPair keys = GenerateCurveKeyPair();
  WriteCurveKeyPair(P("server"), keys);
  struct stat st {};
  ASSERT_EQ(::stat(P("server.key_secret").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  ASSERT_EQ(::stat(P("server.key").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0644u);
  const std::string secret_text = ReadFile(P("server.key_secret"));
  EXPECT_THROW(WriteCurveKeyPair(P("server"), GenerateCurveKeyPair()), Error);  // never overwritten
  EXPECT_EQ(ReadFile(P("server.key_secret")), secret_text);
  const CurveKeyPair read = ReadCurveSecretFile(P("server.key_secret"));
  EXPECT_EQ(read.public_key, keys.public_key);
  EXPECT_EQ(read.secret_key, keys.secret_key);
  EXPECT_EQ(ReadCurvePublicFile(P("server.key")), keys.public_key);
  EXPECT_EQ(ReadCurvePublicFile(P("server.key_secret")), keys.public_key);
  // The public key holds no secret.
  EXPECT_EQ(ReadFile(P("server.key")).find(keys.secret_key), std::string::npos);
  ::chmod(P("server.key_secret").c_str(), 0644);
  try {
    ReadCurveSecretFile(P("server.key_secret"));
    ADD_FAILURE() << "read a secret key readable by others";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("readable by others (mode 0644): chmod 600"), std::string::npos) << e.what();
  }
  // Authorized keys: a folder of *.key files, or a file of keys.
  fs::create_directories(dir_ / "clients");
  const CurveKeyPair a = GenerateCurveKeyPair(), b = GenerateCurveKeyPair();
  WriteCurveKeyPair(P("clients/robot1"), a);
  WriteCurveKeyPair(P("clients/scorpion"), b);
  const auto from_folder = ReadAuthorizedKeys(P("clients"));
  ASSERT_EQ(from_folder.size(), 2u);
  EXPECT_EQ(from_folder.at(a.public_key), "robot1");
  EXPECT_EQ(from_folder.at(b.public_key), "scorpion");
  WriteFileAtomically(P("keys.txt"), "# cell 1\n" + a.public_key + " robot1\n\n" + b.public_key + "\n");
  const auto from_file = ReadAuthorizedKeys(P("keys.txt"));
  EXPECT_EQ(from_file.at(a.public_key), "robot1");
  EXPECT_EQ(from_file.size(), 2u);
  WriteFileAtomically(P("bad.txt"), "not-a-key robot\n");
  EXPECT_THROW(ReadAuthorizedKeys(P("bad.txt")), Error);
  WriteFileAtomically(P("secret.txt"), "secret-key = " + a.secret_key + "\n");
  EXPECT_THROW(ReadAuthorizedKeys(P("secret.txt")), Error);
  WriteFileAtomically(P("empty.txt"), "# nobody\n");
  EXPECT_THROW(ReadAuthorizedKeys(P("empty.txt")), Error);
}

TEST_F(ServiceTest, ANonLoopbackBindNeedsCurveAndKeys) {
  options_.bind = "tcp://0.0.0.0:5555";
  EXPECT_THROW(options_.Check(), Error);
  options_.curve_secret_file = P("server.key_secret");
  EXPECT_THROW(options_.Check(), Error);  // no --authorized-keys
  options_.authorized_keys = P("clients");
  EXPECT_NO_THROW(options_.Check());
  ServeOptions keys_alone;
  keys_alone.db = P("x.sqlite");
  keys_alone.authorized_keys = P("clients");
  EXPECT_THROW(keys_alone.Check(), Error);  // authorized keys without the service's own
}

}  // namespace
}  // namespace flexvi
