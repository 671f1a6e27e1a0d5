#include "flexvi/handeye/calibrate_handeye.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <numeric>
#include <Eigen/Eigenvalues>
#include <random>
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
      if ((m == HandEyeMethod::kShah || m == HandEyeMethod::kLi) && pairs != PairMode::kAll) continue;
      HandEyeOptions o;
      o.bootstrap_samples = 0;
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
  o.bootstrap_samples = 0;
  for (HandEyeMethod m : kAllMethods) {
    o.method = m;
    const auto r = CalibrateHandEye(p, o);
    EXPECT_EQ(r.x_name, "T_base_camera");
    EXPECT_LT(RotationAngleBetween(r.X, T_base_camera), 1e-9) << HandEyeMethodName(m);
    EXPECT_LT(TranslationDistance(r.X, T_base_camera), 1e-6) << HandEyeMethodName(m);
    for (const auto& w : r.warnings) EXPECT_EQ(w.find("setup far better"), std::string::npos) << w;
  }
  // The same poses calibrated as eye-in-hand fit far worse: warned.
  o.setup = HandEyeSetup::kEyeInHand;
  o.method = HandEyeMethod::kParkMartin;
  const auto wrong = CalibrateHandEye(p, o);
  bool warned = false;
  for (const auto& w : wrong.warnings) warned |= w.find("eye-to-hand setup far better") != std::string::npos;
  EXPECT_TRUE(warned);
}

// 20 poses, camera 500 mm from the target, flange rotations up to 30 degrees, 0.05 degrees
// and 0.2 mm noise on every robot and camera pose: the default method beats the best of
// OpenCV's five methods in rotation and translation error, averaged over seeds.
TEST(HandEyeTest, DefaultBeatsOpenCVOnNoisySynthetic) {
  const int seeds = 20;
  double ours_r = 0, ours_t = 0;
  std::map<std::string, std::pair<double, double>> cv_err;
  for (int seed = 1; seed <= seeds; ++seed) {
    SynthHandEyeOptions so;
    so.seed = seed;
    const auto s = MakeSyntheticHandEye(so);
    HandEyeOptions o;
    o.bootstrap_samples = 0;
    const auto r = CalibrateHandEye(s.poses, o);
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

// Every method states a bootstrap std_dev; only the refinement has a covariance, and the
// closed forms say why theirs is absent.
TEST(HandEyeTest, EveryMethodStatesItsStdDevOrWhyNot) {
  SynthHandEyeOptions so;
  so.seed = 3;
  so.num_poses = 12;
  const auto s = MakeSyntheticHandEye(so);
  for (HandEyeMethod m : kAllMethods) {
    HandEyeOptions o;
    o.method = m;
    o.bootstrap_samples = 60;
    const auto r = CalibrateHandEye(s.poses, o);
    ASSERT_TRUE(r.std_dev.available) << HandEyeMethodName(m) << ": " << r.std_dev.reason;
    EXPECT_NE(r.std_dev.method.find("bootstrap over poses"), std::string::npos);
    const Eigen::Vector3d err = r.X.translation() - s.T_flange_camera.translation();
    for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(err[k]), 5 * r.std_dev.translation[k]) << HandEyeMethodName(m) << k;
    if (m == HandEyeMethod::kRefined) {
      EXPECT_TRUE(r.std_dev_covariance.available) << r.std_dev_covariance.reason;
      EXPECT_TRUE(r.has_solver && r.converged);
    } else {
      EXPECT_FALSE(r.std_dev_covariance.available);
      EXPECT_NE(r.std_dev_covariance.reason.find("closed form"), std::string::npos) << HandEyeMethodName(m);
    }
  }
  HandEyeOptions none;
  none.bootstrap_samples = 0;
  const auto r = CalibrateHandEye(s.poses, none);
  EXPECT_FALSE(r.std_dev.available);
  EXPECT_FALSE(r.std_dev.reason.empty());
}

// The refinement's tolerances are options, and a refinement stopped early says so.
TEST(HandEyeTest, NonConvergenceIsRecordedAndWarned) {
  SynthHandEyeOptions so;
  const auto s = MakeSyntheticHandEye(so);
  HandEyeOptions o;
  o.bootstrap_samples = 0;
  o.solver.max_iterations = 1;
  o.solver.function_tolerance = o.solver.parameter_tolerance = o.solver.gradient_tolerance = 0;
  const auto r = CalibrateHandEye(s.poses, o);
  EXPECT_TRUE(r.has_solver);
  EXPECT_FALSE(r.converged);
  bool warned = false;
  for (const auto& w : r.warnings) warned |= w.find("did not converge") != std::string::npos;
  EXPECT_TRUE(warned);
  o.solver.max_iterations = 100;
  o.solver.function_tolerance = 1e-14;
  o.solver.parameter_tolerance = 1e-14;
  o.solver.gradient_tolerance = 1e-16;
  EXPECT_TRUE(CalibrateHandEye(s.poses, o).converged);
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
  HandEyeOptions o;
  o.bootstrap_samples = 0;
  const Rigid3 x0 = CalibrateHandEye(s.poses, o).X;
  EXPECT_LT((CalibrateHandEye(from_2014, o).X.Matrix() - x0.Matrix()).norm(), 1e-6);  // mm entries: 1e-9 relative
  EXPECT_LT((CalibrateHandEye(from_csv, o).X.Matrix() - x0.Matrix()).norm(), 1e-6);  // mm entries: 1e-9 relative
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
  HandEyeOptions fast;
  fast.bootstrap_samples = 0;
  const auto ours = CalibrateHandEye(poses, fast);
  for (const auto& w : ours.warnings) EXPECT_EQ(w.find("setup far better"), std::string::npos) << w;
  // The file's camera frame looks along -z (every camera looks away from where the optical
  // axes meet): stated, and no pose singled out.
  bool minus_z = false;
  for (const auto& w : ours.warnings) {
    EXPECT_EQ(w.find("behind the camera"), std::string::npos) << w;
    minus_z |= w.find("looks along -z") != std::string::npos;
  }
  EXPECT_TRUE(minus_z);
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
  HandEyeOptions tsai = fast;
  tsai.method = HandEyeMethod::kTsaiLenz;
  HandEyeOptions park = fast;
  park.method = HandEyeMethod::kParkMartin;
  EXPECT_LT(CalibrateHandEye(poses, tsai).translation_variance_sum,
            1.05 * CalibrateHandEye(poses, park).translation_variance_sum);
  // The peers' figure for OpenCV's Park on this file (../shared/notes/peer-figures.md).
  EXPECT_LT(ours.translation_variance_sum, 0.80);
}

Eigen::Vector3d RotationError(const Rigid3& estimate, const Rigid3& truth) {
  return LogSO3(estimate.RotationMatrix() * truth.RotationMatrix().transpose());  // parent-frame axes
}

SynthHandEyeOptions NearHalfTurnX() {
  SynthHandEyeOptions so;
  so.x_rotation_vector = Eigen::Vector3d(0.3, -0.9, 0.3).normalized() * (179.9 * kDeg);
  return so;
}

// Park-Martin as the paper states it, with the log map's own signs (the control: it shows
// that the sets below do flip signs).
Eigen::Matrix3d NaiveParkRotation(const PoseSet& p, PairMode pairs) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  for (const auto& mv : BuildMovements(p.T_base_flange, p.T_camera_target, pairs))
    m += LogSO3(mv.B.RotationMatrix()) * LogSO3(mv.A.RotationMatrix()).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(m.transpose() * m);
  return NearestRotation(eig.operatorInverseSqrt() * m.transpose());
}

// X near 180 degrees (as on the real rig) and movements within noise of 180 degrees, where
// the log map's sign is a coin toss: 20 poses in a row plus 2 half turns of 179.95 degrees,
// each right after its original, as consecutive pairs and as all pairs. Every method stays
// as accurate as on the 20 poses alone.
TEST(HandEyeNumericsTest, HalfTurnsInXAndInMovements) {
  double naive_worst = 0;
  for (int seed = 1; seed <= 10; ++seed) {
    SynthHandEyeOptions so = NearHalfTurnX();
    so.seed = seed;
    so.max_rotation_deg = 45;  // movements of about 20 to 90 degrees
    so.num_half_turns = 2;
    const auto s = MakeSyntheticHandEye(so);
    PoseSet p = s.poses;  // poses 20.. are half turns of poses 0..: put each after its original
    p.T_base_flange.clear();
    p.T_camera_target.clear();
    for (int i = 0; i < so.num_poses; ++i)
      for (int k : {i, i < so.num_half_turns ? so.num_poses + i : -1})
        if (k >= 0) {
          p.T_base_flange.push_back(s.poses.T_base_flange[k]);
          p.T_camera_target.push_back(s.poses.T_camera_target[k]);
        }
    so.num_half_turns = 0;
    const auto plain = MakeSyntheticHandEye(so);  // the same first 20 poses
    for (PairMode pairs : {PairMode::kConsecutive, PairMode::kAll}) {
      naive_worst = std::max(naive_worst, RotationAngleBetween(Rigid3(NaiveParkRotation(p, pairs), Eigen::Vector3d::Zero()),
                                                               Rigid3(s.T_flange_camera.rotation(), Eigen::Vector3d::Zero())) / kDeg);
      for (HandEyeMethod m : kAllMethods) {
        HandEyeOptions o;
        o.method = m;
        o.pairs = pairs;
        o.bootstrap_samples = 0;
        const auto r = CalibrateHandEye(p, o);
        const double err = RotationAngleBetween(r.X, s.T_flange_camera) / kDeg;
        const double err_plain = RotationAngleBetween(CalibrateHandEye(plain.poses, o).X, s.T_flange_camera) / kDeg;
        EXPECT_GE(r.near_half_turn_movements, 2);
        EXPECT_LT(err, std::max(0.1, 3 * err_plain)) << HandEyeMethodName(m) << " seed " << seed;
        EXPECT_LT(TranslationDistance(r.X, s.T_flange_camera), 2.0) << HandEyeMethodName(m) << " seed " << seed;
      }
    }
  }
  std::printf("Park-Martin with the log map's own signs: worst rotation error %.2f deg\n", naive_worst);
  EXPECT_GT(naive_worst, 1.0);  // the sets do reach the sign flip
}

// The same poses in mm and in m give the same X, to 1e-9 relative, for every method (X
// and movements near 180 degrees included, so that every path is taken).
TEST(HandEyeNumericsTest, MillimetresAndMetresGiveTheSameX) {
  SynthHandEyeOptions so = NearHalfTurnX();
  so.num_half_turns = 2;
  const auto s = MakeSyntheticHandEye(so);
  PoseSet metres = s.poses;
  metres.unit = "m";
  for (auto* set : {&metres.T_base_flange, &metres.T_camera_target})
    for (auto& t : *set) t = Rigid3(t.rotation(), t.translation() / 1000.0);
  for (PairMode pairs : {PairMode::kAll, PairMode::kConsecutive})
    for (HandEyeMethod m : kAllMethods) {
      HandEyeOptions o;
      o.method = m;
      o.pairs = pairs;
      o.bootstrap_samples = 0;
      const auto mm = CalibrateHandEye(s.poses, o), m1 = CalibrateHandEye(metres, o);
      std::printf("%-10s mm vs m: rotation %.2g rad, translation %.2g relative\n", HandEyeMethodName(m).c_str(),
                  RotationAngleBetween(mm.X, m1.X),
                  (m1.X.translation() * 1000.0 - mm.X.translation()).norm() / mm.X.translation().norm());
      EXPECT_LT(RotationAngleBetween(mm.X, m1.X), 1e-9) << HandEyeMethodName(m);
      EXPECT_LT((m1.X.translation() * 1000.0 - mm.X.translation()).norm(), 1e-9 * mm.X.translation().norm())
          << HandEyeMethodName(m);
    }
}

// The refinement's rotation covariance, on the rotation manifold, against the Monte-Carlo
// spread of the error over independent noisy sets, with X near 180 degrees (where the
// spread of angle-axis parameters overstates it by a third).
TEST(HandEyeNumericsTest, CovarianceMatchesMonteCarloNearHalfTurn) {
  const int trials = 300;
  Eigen::Vector3d err_rot = Eigen::Vector3d::Zero(), err_trans = Eigen::Vector3d::Zero();
  Eigen::Vector3d var_rot = Eigen::Vector3d::Zero(), var_trans = Eigen::Vector3d::Zero();
  for (int seed = 1; seed <= trials; ++seed) {
    SynthHandEyeOptions so = NearHalfTurnX();
    so.seed = 1000 + seed;
    const auto s = MakeSyntheticHandEye(so);
    HandEyeOptions o;
    o.bootstrap_samples = 0;
    o.check_other_setup = false;
    const auto r = CalibrateHandEye(s.poses, o);
    ASSERT_TRUE(r.std_dev_covariance.available);
    err_rot += (RotationError(r.X, s.T_flange_camera) / kDeg).cwiseAbs2() / trials;
    err_trans += (r.X.translation() - s.T_flange_camera.translation()).cwiseAbs2() / trials;
    var_rot += r.std_dev_covariance.rotation_deg.cwiseAbs2() / trials;
    var_trans += r.std_dev_covariance.translation.cwiseAbs2() / trials;
  }
  for (int k = 0; k < 3; ++k) {
    const double ratio_rot = std::sqrt(err_rot[k] / var_rot[k]), ratio_trans = std::sqrt(err_trans[k] / var_trans[k]);
    std::printf("axis %d: Monte-Carlo / covariance std: rotation %.3f translation %.3f\n", k, ratio_rot, ratio_trans);
    EXPECT_NEAR(ratio_rot, 1.0, 0.15) << k;  // 300 trials: about 4% sampling error
    EXPECT_NEAR(ratio_trans, 1.0, 0.15) << k;
  }
}

// std_dev (the bootstrap over poses) against the Monte-Carlo spread of the error, for every
// method: within a factor 1.5 either way, per axis of rotation and translation.
TEST(HandEyeUncertaintyTest, BootstrapMatchesMonteCarloForEveryMethod) {
  const int trials = 40;
  for (HandEyeMethod m : kAllMethods) {
    Vector6d err = Vector6d::Zero(), var = Vector6d::Zero();
    for (int seed = 1; seed <= trials; ++seed) {
      SynthHandEyeOptions so = NearHalfTurnX();
      so.seed = 2000 + seed;
      so.num_poses = 12;
      const auto s = MakeSyntheticHandEye(so);
      HandEyeOptions o;
      o.method = m;
      o.bootstrap_samples = 50;
      o.seed = seed;
      o.check_other_setup = false;
      const auto r = CalibrateHandEye(s.poses, o);
      ASSERT_TRUE(r.std_dev.available) << r.std_dev.reason;
      Vector6d e;
      e << RotationError(r.X, s.T_flange_camera) / kDeg, r.X.translation() - s.T_flange_camera.translation();
      err += e.cwiseAbs2() / trials;
      Vector6d sd;
      sd << r.std_dev.rotation_deg, r.std_dev.translation;
      var += sd.cwiseAbs2() / trials;
    }
    const double rot = std::sqrt(err.head<3>().sum() / var.head<3>().sum());
    const double trans = std::sqrt(err.tail<3>().sum() / var.tail<3>().sum());
    std::printf("%-10s Monte-Carlo / bootstrap std: rotation %.3f translation %.3f\n", HandEyeMethodName(m).c_str(),
                rot, trans);
    EXPECT_GT(rot, 1 / 1.5) << HandEyeMethodName(m);
    EXPECT_LT(rot, 1.5) << HandEyeMethodName(m);
    EXPECT_GT(trans, 1 / 1.5) << HandEyeMethodName(m);
    EXPECT_LT(trans, 1.5) << HandEyeMethodName(m);
  }
}

// Our Daniilidis (with the sign guard) equals OpenCV's on ordinary movements, given poses
// whose characteristic length is 1 (so that our unit normalisation changes nothing).
TEST(HandEyeNumericsTest, DaniilidisMatchesOpenCV) {
  SynthHandEyeOptions so;
  so.seed = 7;
  PoseSet p = MakeSyntheticHandEye(so).poses;
  const double L = CharacteristicLength(p.T_base_flange, p.T_camera_target);
  for (auto* set : {&p.T_base_flange, &p.T_camera_target})
    for (auto& t : *set) t = Rigid3(t.rotation(), t.translation() / L);
  HandEyeOptions o;
  o.method = HandEyeMethod::kDaniilidis;
  o.bootstrap_samples = 0;
  const Rigid3 ours = CalibrateHandEye(p, o).X, theirs = OpenCVHandEye(p, cv::CALIB_HAND_EYE_DANIILIDIS);
  EXPECT_LT(RotationAngleBetween(ours, theirs), 1e-8);
  EXPECT_LT(TranslationDistance(ours, theirs), 1e-8);
}

// Camera poses that put the target behind the camera (here turned half a turn about the
// camera's x axis, so that it looks away) are named.
TEST(HandEyeTest, WarnsWhenTheTargetIsBehindTheCamera) {
  const auto s = MakeSyntheticHandEye({});
  PoseSet p = s.poses;
  HandEyeOptions o;
  o.bootstrap_samples = 0;
  auto behind = [&](const HandEyeResult& r) {
    for (const auto& w : r.warnings)
      if (w.find("behind the camera") != std::string::npos) return true;
    return false;
  };
  EXPECT_FALSE(behind(CalibrateHandEye(p, o)));
  for (int i : {3, 8, 15})
    p.T_camera_target[i] = Rigid3::FromAxisAngle(Eigen::Vector3d(M_PI, 0, 0), Eigen::Vector3d::Zero()) * p.T_camera_target[i];
  o.allow_degenerate = true;
  const auto r = CalibrateHandEye(p, o);
  ASSERT_TRUE(behind(r));
  bool named = false;
  for (const auto& w : r.warnings) named |= w.find("in 3 of 20 poses (3, 8, 15;") != std::string::npos;
  EXPECT_TRUE(named);
}

// Held-out check on the real poses: X from disjoint halves (8 and 9 of the 17 poses)
// differs by what std_dev predicts for halves (its variance times 17/8 + 17/9, variance
// falling as 1/n), within a factor 1.5 either way, over 100 random splits.
TEST(HandEyeRealTest, StdDevPredictsDisjointHalves) {
  const std::string path = std::string(FLEXVI_SHARED_DATA) + "/handeye/srm-2013-11-14-1210.json";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no ../shared/data (hand-eye poses); skipped";
  const PoseSet poses = LoadPoseSet(path);
  const size_t n = poses.T_base_flange.size();
  for (HandEyeMethod m : {HandEyeMethod::kRefined, HandEyeMethod::kParkMartin, HandEyeMethod::kLi}) {
    HandEyeOptions o;
    o.method = m;
    o.check_other_setup = false;
    const auto full = CalibrateHandEye(poses, o);
    ASSERT_TRUE(full.std_dev.available);
    std::mt19937 rng(11);
    std::vector<size_t> idx(n);
    std::iota(idx.begin(), idx.end(), 0);
    Vector6d sq = Vector6d::Zero();
    const int splits = 100;
    for (int k = 0; k < splits; ++k) {
      std::shuffle(idx.begin(), idx.end(), rng);
      std::vector<size_t> a(idx.begin(), idx.begin() + n / 2), b(idx.begin() + n / 2, idx.end());
      std::sort(a.begin(), a.end());
      std::sort(b.begin(), b.end());
      const Rigid3 xa = SolveHandEyeSubset(poses.T_base_flange, poses.T_camera_target, a, o);
      const Rigid3 xb = SolveHandEyeSubset(poses.T_base_flange, poses.T_camera_target, b, o);
      Vector6d d;
      d << RotationError(xa, xb) / kDeg, xa.translation() - xb.translation();
      sq += d.cwiseAbs2() / splits;
    }
    const double factor = double(n) / (n / 2) + double(n) / (n - n / 2);
    Vector6d boot, cov = Vector6d::Zero();
    boot << full.std_dev.rotation_deg, full.std_dev.translation;
    if (full.std_dev_covariance.available) cov << full.std_dev_covariance.rotation_deg, full.std_dev_covariance.translation;
    const double rot = std::sqrt(sq.head<3>().sum() / (factor * boot.head<3>().squaredNorm()));
    const double trans = std::sqrt(sq.tail<3>().sum() / (factor * boot.tail<3>().squaredNorm()));
    std::printf("%-8s halves' difference / std_dev prediction: rotation %.2f translation %.2f", HandEyeMethodName(m).c_str(),
                rot, trans);
    if (full.std_dev_covariance.available)
      std::printf("; / covariance prediction: rotation %.2f translation %.2f",
                  std::sqrt(sq.head<3>().sum() / (factor * cov.head<3>().squaredNorm())),
                  std::sqrt(sq.tail<3>().sum() / (factor * cov.tail<3>().squaredNorm())));
    std::printf("\n");
    EXPECT_GT(rot, 1 / 1.5) << HandEyeMethodName(m);
    EXPECT_LT(rot, 1.5) << HandEyeMethodName(m);
    EXPECT_GT(trans, 1 / 1.5) << HandEyeMethodName(m);
    EXPECT_LT(trans, 1.5) << HandEyeMethodName(m);
  }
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
  EXPECT_TRUE(r.converged);
  // Its tolerances are options; stopped after one iteration it says so.
  ReprojectionRefineOptions stop;
  stop.solver.max_iterations = 1;
  stop.solver.function_tolerance = stop.solver.parameter_tolerance = stop.solver.gradient_tolerance = 0;
  EXPECT_FALSE(RefineHandEyeByReprojection(camera, s.poses.T_base_flange, views, x0, s.T_base_target, stop).converged);
}

}  // namespace
}  // namespace flexvi
