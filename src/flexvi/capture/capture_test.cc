// Capture: pairing by timestamp and pixel conversion against constructed inputs, and the
// whole acquisition against Aravis' GigE Vision camera simulator on 127.0.0.1 showing
// boards rendered through a known camera, which a calibration then recovers.
#include <cmath>
#include <memory>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "flexvi/calib/mono_calibration.h"
#include "flexvi/capture/camera_capture.h"
#include "flexvi/capture/frame_pairing.h"
#include "flexvi/capture/pixel_format.h"
#include "flexvi/capture/simulated_camera.h"
#include "flexvi/core/error.h"
#include "flexvi/synth/render.h"
#include "flexvi/target/detect.h"

namespace flexvi {
namespace {

constexpr int64_t kMs = 1000000;  // ns

TEST(FramePairingTest, PairsSimultaneousFramesAndRecordsTheirDifference) {
  const std::vector<int64_t> left = {1000 * kMs, 1100 * kMs, 1200 * kMs};
  const std::vector<int64_t> right = {1000 * kMs + 300000, 1100 * kMs - 1200000, 1200 * kMs};
  const TimestampPairing p = PairByTimestamp(left, right, 2.0);
  ASSERT_EQ(p.pairs.size(), 3u);
  EXPECT_TRUE(p.dropped.empty());
  EXPECT_NEAR(p.pairs[0].dt_ms, -0.3, 1e-9);
  EXPECT_NEAR(p.pairs[1].dt_ms, 1.2, 1e-9);
  EXPECT_NEAR(p.pairs[2].dt_ms, 0.0, 1e-9);
}

TEST(FramePairingTest, DropsPairsFartherApartThanTheLimitWithTheReason) {
  const std::vector<int64_t> left = {0, 100 * kMs, 200 * kMs, 300 * kMs};
  const std::vector<int64_t> right = {kMs / 2, 107 * kMs, 200 * kMs + 5 * kMs, 294 * kMs};
  const TimestampPairing p = PairByTimestamp(left, right, 5.0);
  // 5 ms apart is within the limit, 6 and 7 are beyond it.
  ASSERT_EQ(p.pairs.size(), 2u);
  EXPECT_EQ(p.pairs[0].left, 0);
  EXPECT_EQ(p.pairs[1].left, 2);
  EXPECT_NEAR(p.pairs[1].dt_ms, -5.0, 1e-9);
  ASSERT_EQ(p.dropped.size(), 2u);
  EXPECT_EQ(p.dropped[0].left, 1);
  EXPECT_EQ(p.dropped[0].right, 1);
  EXPECT_NEAR(p.dropped[0].dt_ms, -7.0, 1e-9);
  EXPECT_NE(p.dropped[0].reason.find("dt 7.00 ms exceeds max_pair_dt 5.00 ms"), std::string::npos)
      << p.dropped[0].reason;
  EXPECT_EQ(p.dropped[1].left, 3);
  EXPECT_NEAR(p.dropped[1].dt_ms, 6.0, 1e-9);
}

TEST(FramePairingTest, ALostFrameDoesNotShiftTheLaterPairs) {
  // The right camera lost the second trigger's frame: pairing in sequence would pair
  // left 1 with right 1 (the third trigger's) and so on; by time, left 1 stays alone.
  const std::vector<int64_t> left = {0, 100 * kMs, 200 * kMs, 300 * kMs};
  const std::vector<int64_t> right = {kMs / 10, 200 * kMs + kMs / 10, 300 * kMs - kMs / 10};
  const TimestampPairing p = PairByTimestamp(left, right, 2.0);
  ASSERT_EQ(p.pairs.size(), 3u);
  EXPECT_EQ(p.pairs[1].left, 2);
  EXPECT_EQ(p.pairs[1].right, 1);
  EXPECT_EQ(p.pairs[2].left, 3);
  EXPECT_EQ(p.pairs[2].right, 2);
  ASSERT_EQ(p.dropped.size(), 1u);
  EXPECT_EQ(p.dropped[0].left, 1);
  EXPECT_EQ(p.dropped[0].right, -1);
  EXPECT_NE(p.dropped[0].reason.find("right camera lost"), std::string::npos);
}

TEST(FramePairingTest, AnExposureLaterThanTheNextTriggerStaysWithItsOwn) {
  // The right frame of the second trigger came 60 ms late, nearer the third left frame
  // (40 ms) than its own (60 ms): still paired with its own, and dropped as too far apart.
  const std::vector<int64_t> left = {0, 100 * kMs, 200 * kMs};
  const std::vector<int64_t> right = {0, 160 * kMs, 200 * kMs};
  const TimestampPairing p = PairByTimestamp(left, right, 5.0);
  ASSERT_EQ(p.pairs.size(), 2u);
  EXPECT_EQ(p.pairs[1].left, 2);
  EXPECT_EQ(p.pairs[1].right, 2);
  ASSERT_EQ(p.dropped.size(), 1u);
  EXPECT_EQ(p.dropped[0].left, 1);
  EXPECT_EQ(p.dropped[0].right, 1);
  EXPECT_NEAR(p.dropped[0].dt_ms, -60.0, 1e-9);
}

TEST(FramePairingTest, RefusesBadLimitsAndClocksGoingBackwards) {
  EXPECT_THROW(PairByTimestamp({0}, {0}, 0.0), Error);
  EXPECT_THROW(PairByTimestamp({0}, {0}, std::nan("")), Error);
  EXPECT_THROW(PairByTimestamp({10 * kMs, 0}, {0}, 1.0), Error);
  const TimestampPairing none = PairByTimestamp({0, kMs}, {}, 1.0);
  EXPECT_TRUE(none.pairs.empty());
  EXPECT_EQ(none.dropped.size(), 2u);
}

// A uniform colour (r, g, b) as a GenICam Bayer mosaic whose first row starts with
// `layout`'s two letters ("RG": R at (0,0), G at (0,1); G at (1,0), B at (1,1)).
cv::Mat Mosaic(const std::string& layout, int r, int g, int b) {
  cv::Mat m(8, 10, CV_8UC1);
  const std::string second = layout == "RG" ? "GB" : layout == "BG" ? "GR" : layout == "GR" ? "BG" : "RG";
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x) {
      const char c = (y % 2 == 0 ? layout : second)[x % 2];
      m.at<uint8_t>(y, x) = c == 'R' ? r : c == 'G' ? g : b;
    }
  return m;
}

TEST(PixelFormatTest, BayerLayoutsDemosaicToTheirColour) {
  for (const std::string layout : {"RG", "GR", "GB", "BG"}) {
    const cv::Mat m = Mosaic(layout, 200, 120, 40);
    const cv::Mat bgr = ConvertFrame(m.data, m.total(), m.cols, m.rows, "Bayer" + layout + "8");
    ASSERT_EQ(bgr.type(), CV_8UC3);
    const cv::Vec3b centre = bgr.at<cv::Vec3b>(4, 5);
    EXPECT_NEAR(centre[0], 40, 1) << layout;
    EXPECT_NEAR(centre[1], 120, 1) << layout;
    EXPECT_NEAR(centre[2], 200, 1) << layout;
  }
}

TEST(PixelFormatTest, MonoAndRgbKeepTheirPixels) {
  cv::Mat mono(3, 4, CV_8UC1);
  for (int i = 0; i < 12; ++i) mono.data[i] = static_cast<uint8_t>(20 * i);
  const cv::Mat m = ConvertFrame(mono.data, mono.total(), 4, 3, "Mono8");
  EXPECT_EQ(cv::norm(m, mono, cv::NORM_INF), 0);
  const uint8_t rgb[6] = {200, 100, 50, 1, 2, 3};
  const cv::Mat c = ConvertFrame(rgb, 6, 2, 1, "RGB8");
  EXPECT_EQ(c.at<cv::Vec3b>(0, 0), cv::Vec3b(50, 100, 200));
  EXPECT_EQ(c.at<cv::Vec3b>(0, 1), cv::Vec3b(3, 2, 1));
  EXPECT_THROW(ConvertFrame(rgb, 6, 2, 1, "Mono16"), Error);
  EXPECT_THROW(ConvertFrame(rgb, 5, 2, 1, "RGB8"), Error);   // a frame cut short
  EXPECT_THROW(ConvertFrame(rgb, 6, 0, 1, "Mono8"), Error);
}

TEST(CaptureOptionsTest, CheckRefusesNonsense) {
  CaptureOptions o;
  o.Check();
  o.count = 0;
  EXPECT_THROW(o.Check(), Error);
  o = {};
  o.exposure_us = -1;
  EXPECT_THROW(o.Check(), Error);
  o = {};
  o.pixel_format = "YUV422";
  EXPECT_THROW(o.Check(), Error);
  StereoCaptureOptions s;
  s.Check();
  s.max_pair_dt_ms = 0;
  EXPECT_THROW(s.Check(), Error);
}

// The camera the simulator's images are rendered through.
Camera TrueCamera() {
  return Camera(640, 480, DistortionModel::kOpenCV5,
                {700.0, 698.0, 322.0, 236.0, -0.12, 0.08, 0.0005, -0.0003, 0.0, 0, 0, 0});
}

std::vector<cv::Mat> RenderedBoards(const Camera& camera, const Pattern& pattern, int count, uint64_t seed) {
  PoseSamplingOptions poses;
  poses.min_distance = 300;
  poses.max_distance = 550;
  const TargetRenderer renderer(camera, pattern);
  std::vector<cv::Mat> out;
  for (const Rigid3& T : RandomTargetPoses(camera, pattern, count, seed, poses))
    out.push_back(renderer.Render(T, 0.7, 1.0, seed + out.size()));
  return out;
}

// A simulator, or the test skips saying why it cannot run here.
#define START_SIMULATOR(var, options)                                                     \
  std::unique_ptr<SimulatedCamera> var;                                                   \
  try {                                                                                   \
    var = std::make_unique<SimulatedCamera>(options);                                     \
  } catch (const Error& e) {                                                              \
    GTEST_SKIP() << "Aravis' camera simulator cannot run in this environment: " << e.what(); \
  }

TEST(SimulatorTest, ListsTheSimulatedCamera) {
  SimulatedCameraOptions o;
  o.serial = "FLEXVILIST";
  START_SIMULATOR(sim, o);
  const auto cameras = ListCameras();
  const CameraInfo* found = nullptr;
  for (const auto& c : cameras)
    if (c.id == sim->Id()) found = &c;
  ASSERT_NE(found, nullptr) << "the simulator on 127.0.0.1 was not discovered";
  EXPECT_EQ(found->vendor, "Aravis");
  EXPECT_EQ(found->model, "Fake");
  EXPECT_EQ(found->serial, "FLEXVILIST");
  EXPECT_EQ(found->address, "127.0.0.1");
  EXPECT_EQ(found->protocol, "GigEVision");
}

TEST(SimulatorTest, GrabsTheFramesItWasShownWithSettingsAndTimestamps) {
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  SimulatedCameraOptions o;
  o.serial = "FLEXVIMONO";
  o.scenes = RenderedBoards(TrueCamera(), pattern, 3, 5);
  START_SIMULATOR(sim, o);
  CaptureOptions c;
  c.count = 5;
  c.exposure_us = 4000;
  c.gain_db = 2;
  c.pixel_format = "Mono8";
  std::vector<size_t> progress;
  const CaptureResult r = CaptureFrames(sim->Id(), c, [&](const std::string&, size_t done, size_t total) {
    EXPECT_EQ(total, 5u);
    progress.push_back(done);
  });
  EXPECT_EQ(progress, (std::vector<size_t>{1, 2, 3, 4, 5}));
  EXPECT_EQ(sim->FramesSent(), 5);  // one frame a trigger, no free running
  ASSERT_TRUE(r.settings.exposure_us && r.settings.gain_db);
  EXPECT_DOUBLE_EQ(*r.settings.exposure_us, 4000);
  EXPECT_DOUBLE_EQ(*r.settings.gain_db, 2);
  EXPECT_EQ(r.settings.width, 640);
  EXPECT_EQ(r.settings.pixel_format, "Mono8");
  ASSERT_EQ(r.frames.size(), 5u);
  for (size_t k = 0; k < r.frames.size(); ++k) {
    const Frame& f = r.frames[k];
    ASSERT_EQ(f.image.type(), CV_8UC1);
    EXPECT_EQ(cv::norm(f.image, o.scenes[k % 3], cv::NORM_INF), 0) << "frame " << k << " is not the scene sent";
    EXPECT_EQ(f.trigger, static_cast<int>(k));
    if (k > 0) {
      EXPECT_TRUE(f.frame_id == r.frames[k - 1].frame_id + 1 || (r.frames[k - 1].frame_id == 65535 && f.frame_id == 1));
      EXPECT_GT(f.host_timestamp_ns, r.frames[k - 1].host_timestamp_ns);
      EXPECT_GT(f.device_timestamp_ns, r.frames[k - 1].device_timestamp_ns);
    }
    // The simulator stamps frames with the host's real time; they arrive within a second.
    EXPECT_GE(f.host_timestamp_ns, f.device_timestamp_ns);
    EXPECT_LT(f.host_timestamp_ns - f.device_timestamp_ns, 1000 * kMs);
  }
}

// A camera whose frames arrive as scripted: frame k of the script is lost when its reason
// is not empty.
class ScriptedSource : public FrameSource {
 public:
  explicit ScriptedSource(std::vector<std::pair<uint64_t, std::string>> script) : script_(std::move(script)) {}
  void Trigger() override { ++triggers; }
  std::optional<Frame> WaitFrame(double) override {
    if (next_ >= script_.size()) return std::nullopt;
    Frame f;
    f.frame_id = script_[next_].first;
    f.lost = script_[next_].second;
    if (f.lost.empty()) f.image = cv::Mat(2, 2, CV_8UC1, cv::Scalar(static_cast<int>(next_)));
    ++next_;
    return f;
  }
  int triggers = 0;

 private:
  std::vector<std::pair<uint64_t, std::string>> script_;
  size_t next_ = 0;
};

TEST(CaptureLoopTest, AnIncompleteFrameIsTriggeredAgainAndRecorded) {
  // Frame 3 arrives incomplete, then one with no id (the camera's id for it unknown).
  ScriptedSource source({{1, ""}, {2, ""}, {3, "cam lost frame 3: packets lost"}, {4, ""}, {0, "cam lost it"}, {5, ""}});
  CaptureOptions o;
  o.count = 4;
  CaptureResult r;
  GrabTriggered(&source, "cam", o, nullptr, &r);
  EXPECT_EQ(source.triggers, 6);
  ASSERT_EQ(r.frames.size(), 4u);
  ASSERT_EQ(r.lost.size(), 2u);
  EXPECT_EQ(r.lost[0].trigger, 2);
  EXPECT_EQ(r.lost[0].frame_id, 3u);
  EXPECT_EQ(r.lost[0].reason, "cam lost frame 3: packets lost");
  EXPECT_EQ(r.lost[1].trigger, 3);
  const std::vector<uint64_t> ids = {1, 2, 4, 5};
  for (size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(r.frames[k].trigger, static_cast<int>(k));
    EXPECT_EQ(r.frames[k].frame_id, ids[k]);
  }
}

TEST(CaptureLoopTest, MoreLostFramesThanAllowedOrAnUnseenGapFailWithTheReason) {
  const auto error_of = [](std::vector<std::pair<uint64_t, std::string>> script, int max_lost) {
    ScriptedSource source(std::move(script));
    CaptureOptions o;
    o.count = 3;
    o.max_lost_frames = max_lost;
    CaptureResult r;
    try {
      GrabTriggered(&source, "cam", o, nullptr, &r);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error_of({{1, ""}, {2, "cam lost frame 2: packets lost"}, {3, ""}, {4, ""}}, 0),
            "cam lost frame 2: packets lost (1 incomplete frames, more than max_lost_frames 0): check the link "
            "to the camera, then capture again");
  // A gap no lost frame explains: another program took frames.
  EXPECT_NE(error_of({{1, ""}, {3, ""}, {4, ""}}, 3).find("lost frames between frame ids 1 and 3"),
            std::string::npos);
  EXPECT_NE(error_of({{1, ""}}, 3).find("sent no frame within 2000 ms of trigger 2"), std::string::npos);
}

TEST(SimulatorTest, BayerAndRgbFramesBecomeColourImagesOfTheScene) {
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  SimulatedCameraOptions o;
  o.serial = "FLEXVICOLOR";
  o.scenes = RenderedBoards(TrueCamera(), pattern, 1, 9);
  START_SIMULATOR(sim, o);
  for (const std::string format : {"BayerRG8", "RGB8"}) {
    CaptureOptions c;
    c.count = 1;
    c.pixel_format = format;
    const CaptureResult r = CaptureFrames(sim->Id(), c);
    ASSERT_EQ(r.frames.size(), 1u);
    const cv::Mat& image = r.frames[0].image;
    ASSERT_EQ(image.type(), CV_8UC3) << format;
    EXPECT_EQ(r.frames[0].pixel_format, format);
    cv::Mat grey;
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
    // RGB8 carries the scene in each channel; a grey mosaic demosaics to the scene up to
    // interpolation across the board's edges.
    const double mean_abs = cv::norm(grey, o.scenes[0], cv::NORM_L1) / grey.total();
    EXPECT_LT(mean_abs, format == "RGB8" ? 0.5 : 3.0) << format;
  }
}

TEST(SimulatorTest, CaptureThenCalibrateRecoversTheRenderedCamera) {
  const Camera truth = TrueCamera();
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  SimulatedCameraOptions o;
  o.serial = "FLEXVICALIB";
  o.scenes = RenderedBoards(truth, pattern, 15, 21);
  START_SIMULATOR(sim, o);
  CaptureOptions c;
  c.count = 15;
  c.pixel_format = "Mono8";
  const CaptureResult r = CaptureFrames(sim->Id(), c);
  std::vector<Detection> detections;
  DetectorOptions d;
  d.cache_dir = "";
  for (size_t k = 0; k < r.frames.size(); ++k) {
    detections.push_back(DetectInImage(r.frames[k].image, pattern, d));
    detections.back().file = "frame_" + std::to_string(k);
  }
  const auto views = ViewsFromDetections(pattern, detections);
  ASSERT_GE(views.size(), 12u);
  MonoCalibrationOptions m;
  m.std_dev_options.bootstrap_samples = 30;
  const MonoCalibrationResult cal = CalibrateCamera(views, 640, 480, m);
  // Tolerance 1 px for each (0.14% of the focal length; rendered with blur 0.7 px and
  // noise 1 grey level, 15 views; measured 0.03-0.17 px off).
  const auto& p = cal.camera.params();
  const auto& t = truth.params();
  EXPECT_NEAR(p[0], t[0], 1.0);
  EXPECT_NEAR(p[1], t[1], 1.0);
  EXPECT_NEAR(p[2], t[2], 1.0);
  EXPECT_NEAR(p[3], t[3], 1.0);
  EXPECT_LT(cal.rms_px, 0.3);
  std::printf("recovered fx %.2f fy %.2f cx %.2f cy %.2f (truth 700 698 322 236), rms %.3f px\n", p[0], p[1], p[2],
              p[3], cal.rms_px);
}

TEST(SimulatorTest, StereoPairsByTimestampAndDropsALateFrame) {
  // GigE Vision's control port is fixed: the second camera answers on the host's network
  // address (traffic between the host's own addresses stays inside it).
  const std::string second = LocalNetworkAddress();
  if (second.empty()) GTEST_SKIP() << "a second simulated camera needs a network interface besides loopback; none is up";
  SimulatedCameraOptions lo, ro;
  lo.serial = "FLEXVILEFT";
  ro.serial = "FLEXVIRIGHT";
  ro.address = second;
  // The right camera's third exposure 400 ms late. The limit is wide (150 ms) because the
  // simulators share a loaded test machine: their frames are stamped when their thread
  // runs, tens of ms apart at worst; real cameras expose on the trigger's arrival.
  ro.late_ms[2] = 400;
  for (const PairClock clock : {PairClock::kHost, PairClock::kDevice}) {
    START_SIMULATOR(left, lo);  // new simulators: frame numbers from 0 again
    START_SIMULATOR(right, ro);
    StereoCaptureOptions s;
    s.capture.count = 5;
    // Triggers 1 s apart: a frame 400 ms late is nearer its own trigger than the next.
    s.capture.interval_s = 1.0;
    s.max_pair_dt_ms = 150;
    s.clock = clock;
    const StereoCaptureResult r = CaptureStereo(left->Id(), right->Id(), s);
    std::string why;
    for (const auto& d : r.dropped) why += "trigger " + std::to_string(d.trigger) + ": " + d.reason + "; ";
    for (const auto& p : r.pairs)
      why += "pair dt " + std::to_string(p.dt_ms) + " triggers " + std::to_string(p.left.trigger) + "/" +
             std::to_string(p.right.trigger) + " ids " + std::to_string(p.left.frame_id) + "/" +
             std::to_string(p.right.frame_id) + "; ";
    // A loaded machine can make the simulator lose a frame (Aravis marks it timed out);
    // such a trigger is dropped with its reason, which is right, and is allowed here. The
    // late exposure must be dropped for being late, and every other trigger paired.
    std::vector<DroppedStereoFrame> late;
    size_t lost = 0;
    for (const auto& d : r.dropped) {
      if (d.reason.find("lost frame") != std::string::npos) ++lost;
      else late.push_back(d);
    }
    EXPECT_LE(lost, 1u) << why;
    ASSERT_EQ(r.pairs.size() + lost, 4u) << why;
    for (const auto& p : r.pairs) {
      EXPECT_LT(std::abs(p.dt_ms), 150.0);
      EXPECT_NE(p.left.trigger, 2);
      EXPECT_EQ(p.left.trigger, p.right.trigger);
    }
    ASSERT_EQ(late.size(), 1u) << why;
    EXPECT_EQ(late[0].trigger, 2);
    ASSERT_TRUE(late[0].left && late[0].right);
    EXPECT_LT(late[0].dt_ms, -250.0);  // left minus right: the right frame is 400 ms late
    EXPECT_NE(late[0].reason.find("exceeds max_pair_dt 150.00 ms"), std::string::npos) << late[0].reason;
    EXPECT_EQ(r.clock, clock == PairClock::kHost ? "host" : "device");
  }
}

TEST(SimulatorTest, ErrorsNameTheProblem) {
  SimulatedCameraOptions o;
  o.serial = "FLEXVIERR";
  START_SIMULATOR(sim, o);
  try {
    CaptureFrames("no-such-camera", CaptureOptions{});
    FAIL() << "an unknown id was accepted";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("no camera 'no-such-camera'"), std::string::npos) << m;
    EXPECT_NE(m.find(sim->Id()), std::string::npos) << "the message lists the cameras found: " << m;
  }
  CaptureOptions c;
  c.exposure_us = 1e12;
  try {
    CaptureFrames(sim->Id(), c);
    FAIL() << "an exposure out of range was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("outside"), std::string::npos) << e.what();
  }
  EXPECT_THROW(CaptureStereo(sim->Id(), sim->Id(), StereoCaptureOptions{}), Error);
}

TEST(SimulatorTest, OneCameraByItsIdAndByItsAddressIsOneCamera) {
  SimulatedCameraOptions o;
  o.serial = "FLEXVITWICE";
  START_SIMULATOR(sim, o);
  const auto found = ListCameras();
  const auto by_id = FindCamera(found, sim->Id());
  const auto by_address = FindCamera(found, "127.0.0.1");
  ASSERT_TRUE(by_id && by_address) << "the simulator on 127.0.0.1 was not discovered";
  EXPECT_EQ(by_address->id, sim->Id());
  EXPECT_FALSE(FindCamera(found, "no-such-camera").has_value());
  // Refused before either camera is opened, in both orders (opened twice, the second open
  // failed with a register timeout instead); the message names both spellings.
  for (const auto& [left, right] : {std::pair<std::string, std::string>{sim->Id(), "127.0.0.1"},
                                    std::pair<std::string, std::string>{"127.0.0.1", sim->Id()}}) {
    try {
      CaptureStereo(left, right, StereoCaptureOptions{});
      FAIL() << "one camera named by its id and its address was taken as two";
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("the left and right camera are one camera ('" + sim->Id() + "'"), std::string::npos) << m;
      EXPECT_NE(m.find("'127.0.0.1'"), std::string::npos) << m;
      EXPECT_EQ(m.find("timeout"), std::string::npos) << m;
    }
  }
  EXPECT_EQ(sim->FramesSent(), 0);
}

TEST(SimulatorTest, AFrameLaterThanTheTimeoutIsAnError) {
  SimulatedCameraOptions o;
  o.serial = "FLEXVISLOW";
  o.late_ms[1] = 800;  // the second frame 800 ms late
  START_SIMULATOR(sim, o);
  {
    // No trigger, no frame: triggered mode does not run free.
    auto camera = CaptureCamera::Open(sim->Id());
    camera->StartTriggered(4);
    EXPECT_FALSE(camera->WaitFrame(300).has_value());
    camera->Stop();
  }
  CaptureOptions c;
  c.count = 3;
  c.timeout_ms = 300;
  try {
    CaptureFrames(sim->Id(), c);
    FAIL() << "a frame 800 ms late with a 300 ms timeout was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("sent no frame within 300 ms of trigger 2"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace flexvi
