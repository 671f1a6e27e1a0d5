#include "flexvi/handeye/calibrate_handeye.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/synth/handeye_poses.h"

namespace flexvi {
namespace {

constexpr double kDeg = M_PI / 180.0;

Rigid3 OpenCVHandEye(const PoseSet& p, cv::HandEyeCalibrationMethod method) {
  std::vector<cv::Mat> rg, tg, rv, tv;
  for (size_t i = 0; i < p.T_base_flange.size(); ++i) {
    cv::Mat m;
    cv::eigen2cv(Eigen::Matrix3d(p.T_base_flange[i].RotationMatrix()), m);
    rg.push_back(m.clone());
    cv::eigen2cv(Eigen::Vector3d(p.T_base_flange[i].translation()), m);
    tg.push_back(m.clone());
    cv::eigen2cv(Eigen::Matrix3d(p.T_camera_target[i].RotationMatrix()), m);
    rv.push_back(m.clone());
    cv::eigen2cv(Eigen::Vector3d(p.T_camera_target[i].translation()), m);
    tv.push_back(m.clone());
  }
  cv::Mat r, t;
  cv::calibrateHandEye(rg, tg, rv, tv, r, t, method);
  Eigen::Matrix3d re;
  Eigen::Vector3d te;
  cv::cv2eigen(r, re);
  cv::cv2eigen(t, te);
  return Rigid3(re, te);
}

const std::vector<std::pair<const char*, cv::HandEyeCalibrationMethod>> kOpenCVMethods = {
    {"tsai", cv::CALIB_HAND_EYE_TSAI}, {"park", cv::CALIB_HAND_EYE_PARK},
    {"horaud", cv::CALIB_HAND_EYE_HORAUD}, {"andreff", cv::CALIB_HAND_EYE_ANDREFF},
    {"daniilidis", cv::CALIB_HAND_EYE_DANIILIDIS}};

const HandEyeMethod kAllMethods[] = {HandEyeMethod::kRefined, HandEyeMethod::kParkMartin,
                                     HandEyeMethod::kTsaiLenz, HandEyeMethod::kHoraud,
                                     HandEyeMethod::kAndreff, HandEyeMethod::kDaniilidis,
                                     HandEyeMethod::kShah, HandEyeMethod::kLi};

TEST(HandEyeTest, NoiseFreeEveryMethodRecoversX) {
  SynthHandEyeOptions so;
  so.rotation_noise_deg = 0;
  so.translation_noise = 0;
  const auto s = MakeSyntheticHandEye(so);
  for (PairMode pairs : {PairMode::kAll, PairMode::kConsecutive}) {
    for (HandEyeMethod m : kAllMethods) {
      if ((m == HandEyeMethod::kDaniilidis || m == HandEyeMethod::kShah || m == HandEyeMethod::kLi) &&
          pairs != PairMode::kAll)
        continue;
      HandEyeOptions o;
      o.method = m;
      o.pairs = pairs;
      const auto r = CalibrateHandEye(s.poses, o);
      EXPECT_LT(RotationAngleBetween(r.X, s.T_flange_camera), 1e-9) << HandEyeMethodName(m);
      EXPECT_LT(TranslationDistance(r.X, s.T_flange_camera), 1e-9 * 1000) << HandEyeMethodName(m);
      EXPECT_LT(r.translation_variance_sum, 1e-12) << HandEyeMethodName(m);
    }
  }
}

TEST(HandEyeTest, EyeToHandRecoversBaseCamera) {
  // Camera fixed in the base frame, target on the flange.
  const Rigid3 T_base_camera = Rigid3::FromAxisAngle(Eigen::Vector3d(2.0, 0.3, -0.4), Eigen::Vector3d(1200, -200, 600));
  const Rigid3 T_flange_target = Rigid3::FromAxisAngle(Eigen::Vector3d(0.1, 0.2, 0.3), Eigen::Vector3d(10, 20, 80));
  SynthHandEyeOptions so;
  so.rotation_noise_deg = 0;
  so.translation_noise = 0;
  PoseSet p = MakeSyntheticHandEye(so).poses;  // only its robot poses are used
  p.T_camera_target.clear();
  for (const auto& g : p.T_base_flange) p.T_camera_target.push_back(T_base_camera.Inverse() * g * T_flange_target);
  HandEyeOptions o;
  o.setup = HandEyeSetup::kEyeToHand;
  for (HandEyeMethod m : kAllMethods) {
    o.method = m;
    const auto r = CalibrateHandEye(p, o);
    EXPECT_EQ(r.x_name, "T_base_camera");
    EXPECT_LT(RotationAngleBetween(r.X, T_base_camera), 1e-9) << HandEyeMethodName(m);
    EXPECT_LT(TranslationDistance(r.X, T_base_camera), 1e-6) << HandEyeMethodName(m);
  }
}

// 20 poses, camera 500 mm from the target, flange rotations up to 30 degrees, 0.05 degrees
// and 0.2 mm noise on every robot and camera pose: the default method beats the best of
// OpenCV's five methods in rotation and translation error, averaged over seeds.
TEST(HandEyeTest, DefaultBeatsOpenCVOnNoisySynthetic) {
  const int seeds = 10;
  double ours_r = 0, ours_t = 0;
  std::map<std::string, std::pair<double, double>> cv_err;
  for (int seed = 1; seed <= seeds; ++seed) {
    SynthHandEyeOptions so;
    so.seed = seed;
    const auto s = MakeSyntheticHandEye(so);
    const auto r = CalibrateHandEye(s.poses, HandEyeOptions());
    ours_r += RotationAngleBetween(r.X, s.T_flange_camera) / kDeg / seeds;
    ours_t += TranslationDistance(r.X, s.T_flange_camera) / seeds;
    for (const auto& [name, method] : kOpenCVMethods) {
      const Rigid3 x = OpenCVHandEye(s.poses, method);
      cv_err[name].first += RotationAngleBetween(x, s.T_flange_camera) / kDeg / seeds;
      cv_err[name].second += TranslationDistance(x, s.T_flange_camera) / seeds;
    }
  }
  double best_r = 1e9, best_t = 1e9;
  for (const auto& [name, e] : cv_err) {
    best_r = std::min(best_r, e.first);
    best_t = std::min(best_t, e.second);
    std::printf("opencv %-10s rotation %.4f deg translation %.3f mm\n", name.c_str(), e.first, e.second);
  }
  std::printf("ours (refined)    rotation %.4f deg translation %.3f mm\n", ours_r, ours_t);
  EXPECT_LT(ours_r, best_r);
  EXPECT_LT(ours_t, best_t);
}

TEST(HandEyeTest, ReportsStdDevThatMatchesTheError) {
  SynthHandEyeOptions so;
  so.seed = 3;
  const auto s = MakeSyntheticHandEye(so);
  const auto r = CalibrateHandEye(s.poses, HandEyeOptions());
  const Eigen::Vector3d err = r.X.translation() - s.T_flange_camera.translation();
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(r.translation_std[k], 0);
    EXPECT_LT(std::abs(err[k]), 4 * r.translation_std[k]) << k;
  }
}

TEST(PoseSetTest, DirectionsAndFormatsGiveTheSameX) {
  SynthHandEyeOptions so;
  so.seed = 4;
  const auto s = MakeSyntheticHandEye(so);
  // 2014 JSON (T_object_camera, inverted on reading) round trip.
  const PoseSet from_2014 = ParsePoseSetJson(PoseSetToJson(s.poses), "test.json");
  // Quaternion CSV in the forward direction, columns in wxyz-free, named form.
  std::string csv = "T_base_flange.tx,T_base_flange.ty,T_base_flange.tz,T_base_flange.qx,T_base_flange.qy,"
                    "T_base_flange.qz,T_base_flange.qw,T_camera_target.qw,T_camera_target.qx,T_camera_target.qy,"
                    "T_camera_target.qz,T_camera_target.tx,T_camera_target.ty,T_camera_target.tz\n";
  char buf[512];
  for (size_t i = 0; i < s.poses.T_base_flange.size(); ++i) {
    const auto& g = s.poses.T_base_flange[i];
    const auto& v = s.poses.T_camera_target[i];
    const Eigen::Vector4d qg = g.QuaternionXyzw(), qv = v.QuaternionXyzw();
    std::snprintf(buf, sizeof(buf), "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n",
                  g.translation().x(), g.translation().y(), g.translation().z(), qg[0], qg[1], qg[2], qg[3],
                  qv[3], qv[0], qv[1], qv[2], v.translation().x(), v.translation().y(), v.translation().z());
    csv += buf;
  }
  const PoseSet from_csv = ParsePoseSetCsv(csv, "test.csv");
  const Rigid3 x0 = CalibrateHandEye(s.poses, {}).X;
  EXPECT_LT((CalibrateHandEye(from_2014, {}).X.Matrix() - x0.Matrix()).norm(), 1e-6);  // mm entries: 1e-9 relative
  EXPECT_LT((CalibrateHandEye(from_csv, {}).X.Matrix() - x0.Matrix()).norm(), 1e-6);  // mm entries: 1e-9 relative
}

TEST(PoseSetTest, BadInputIsAnError) {
  const std::string eye = "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]";
  auto doc = [&](const std::string& first) {
    return "{\"poses\": [{\"T_base_flange\": " + first + ", \"T_object_camera\": " + eye + "}, " +
           "{\"T_base_flange\": " + eye + ", \"T_object_camera\": " + eye + "}, " +
           "{\"T_base_flange\": " + eye + ", \"T_object_camera\": " + eye + "}]}";
  };
  EXPECT_NO_THROW(ParsePoseSetJson(doc(eye), "ok.json"));
  EXPECT_THROW(ParsePoseSetJson(doc("[[1.2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]"), "x"), Error);
  EXPECT_THROW(ParsePoseSetJson(doc("[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,1,1]]"), "x"), Error);
  EXPECT_THROW(ParsePoseSetJson(doc("[[1,0,0,NaN],[0,1,0,0],[0,0,1,0],[0,0,0,1]]"), "x"), Error);
  EXPECT_THROW(ParsePoseSetJson(doc("[[1,0,0,null],[0,1,0,0],[0,0,1,0],[0,0,0,1]]"), "x"), Error);
  EXPECT_THROW(ParsePoseSetJson("{\"poses\": [{\"T_base_flange\": " + eye + ", \"T_object_camera\": " + eye + "}]}", "x"), Error);
  EXPECT_THROW(ParsePoseSetJson("{\"poses\": [{\"T_base_flange\": " + eye + "}, {\"T_base_flange\": " + eye +
                                    "}, {\"T_base_flange\": " + eye + ", \"T_object_camera\": " + eye + "}]}", "x"),
               Error);
  EXPECT_THROW(ParsePoseSetJson("not json", "x"), Error);
}

TEST(HandEyeTest, DegenerateMotionsAreRefusedUnlessAllowed) {
  SynthHandEyeOptions so;
  so.max_rotation_deg = 0.5;  // almost pure translations
  so.rotation_noise_deg = 0;
  so.translation_noise = 0;
  const auto s = MakeSyntheticHandEye(so);
  EXPECT_THROW(CalibrateHandEye(s.poses, {}), Error);
  HandEyeOptions o;
  o.allow_degenerate = true;
  const auto r = CalibrateHandEye(s.poses, o);
  EXPECT_FALSE(r.warnings.empty());
  // Rotations about a single axis only.
  PoseSet p = s.poses;
  const Rigid3 X = s.T_flange_camera, C = s.T_base_target;
  for (size_t i = 0; i < p.T_base_flange.size(); ++i) {
    p.T_base_flange[i] = Rigid3::FromAxisAngle(Eigen::Vector3d(0, 0, 0.1 * i), Eigen::Vector3d(10.0 * i, 0, 0));
    p.T_camera_target[i] = (p.T_base_flange[i] * X).Inverse() * C;
  }
  EXPECT_THROW(CalibrateHandEye(p, {}), Error);
}

// Real data: the default method gives a smaller translation variance sum of T_base_target
// than every one of OpenCV's five methods on the same poses.
TEST(HandEyeRealTest, DefaultBeatsOpenCVOnRealPoses) {
  const std::string path = std::string(FLEXVI_SHARED_DATA) + "/handeye/srm-2013-11-14-1210.json";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no ../shared/data (hand-eye poses); skipped";
  const PoseSet poses = LoadPoseSet(path);
  ASSERT_EQ(poses.T_base_flange.size(), 17u);
  const auto ours = CalibrateHandEye(poses, {});
  for (const auto& [name, method] : kOpenCVMethods) {
    HandEyeResult theirs;
    theirs.X = OpenCVHandEye(poses, method);
    EvaluateHandEye(poses, {}, &theirs);
    std::printf("opencv %-10s variance sum %.4f mm^2\n", name, theirs.translation_variance_sum);
    EXPECT_LT(ours.translation_variance_sum, theirs.translation_variance_sum) << name;
  }
  std::printf("ours (refined)    variance sum %.4f mm^2\n", ours.translation_variance_sum);
  // X turns by about 180 degrees here, where Tsai-Lenz's parametrisation degenerates:
  // OpenCV's Tsai gives 28 mm^2; ours, re-solved relative to a first estimate, matches Park.
  HandEyeOptions tsai;
  tsai.method = HandEyeMethod::kTsaiLenz;
  HandEyeOptions park;
  park.method = HandEyeMethod::kParkMartin;
  EXPECT_LT(CalibrateHandEye(poses, tsai).translation_variance_sum,
            1.05 * CalibrateHandEye(poses, park).translation_variance_sum);
  // The peers' figure for OpenCV's Park on this file (../shared/notes/peer-figures.md).
  EXPECT_LT(ours.translation_variance_sum, 0.80);
}

}  // namespace
}  // namespace flexvi

#include "flexvi/handeye/reprojection_refine.h"
#include "flexvi/synth/render.h"

namespace flexvi {
namespace {

// From corners seen in images (0.2 px noise) and exact robot poses, the reprojection
// refinement recovers X from a start 1 degree and 5 mm off.
TEST(HandEyeReprojectionTest, RecoversXFromCorners) {
  SynthHandEyeOptions so;
  so.rotation_noise_deg = 0;
  so.translation_noise = 0;
  const auto s = MakeSyntheticHandEye(so);
  const Camera camera = ExampleCamera();
  const Pattern pattern = Pattern::Parse("chessboard:9x7:20");
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 0.2);
  std::vector<CornerObservations> views;
  for (const auto& v : s.poses.T_camera_target) {
    CornerObservations c;
    c.object_points = pattern.Points();
    for (const auto& p : c.object_points)
      c.image_points.push_back(camera.Project(v * p) + Eigen::Vector2d(noise(rng), noise(rng)));
    views.push_back(c);
  }
  const Rigid3 x0 = Rigid3::FromAxisAngle(Eigen::Vector3d(0.01, -0.01, 0.01), Eigen::Vector3d(5, -3, 2)) * s.T_flange_camera;
  const auto r = RefineHandEyeByReprojection(camera, s.poses.T_base_flange, views, x0, s.T_base_target);
  EXPECT_LT(RotationAngleBetween(r.X, s.T_flange_camera) / kDeg, 0.01);
  EXPECT_LT(TranslationDistance(r.X, s.T_flange_camera), 0.2);
  EXPECT_NEAR(r.rms_px, 0.2 * std::sqrt(2.0), 0.03);
}

}  // namespace
}  // namespace flexvi
