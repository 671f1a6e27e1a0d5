#include <algorithm>
#include <filesystem>
#include <random>

#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

#include "flexvi/core/error.h"
#include "flexvi/experiments/handeye_outliers.h"
#include "flexvi/pipeline/camera_pipeline.h"
#include "flexvi/pipeline/handeye_calibration.h"
#include "flexvi/pipeline/image_sets.h"
#include "flexvi/pipeline/stereo_pipeline.h"
#include "flexvi/synth/projected_views.h"
#include "flexvi/synth/handeye_poses.h"
#include "flexvi/synth/render.h"
#include "flexvi/calib/stereo_calibration.h"

namespace flexvi {
namespace {

const Pattern kPattern = Pattern::Parse("chessboard:9x7:20");

double AngleDeg(const Rigid3& a, const Rigid3& b) { return (a.Inverse() * b).AxisAngle().norm() * 180 / M_PI; }

// A focal length of 1e-100 px (positive, legal in a camera file) wrote null coordinates
// into ground_truth.json; images beyond what rendering can hold are refused too.
TEST(SynthTest, CamerasWithoutAMeaningfulProjectionAreRefused) {
  const Camera example = ExampleCamera();
  auto tiny = example.params();
  tiny[0] = 1e-100;
  const Camera tiny_f(example.width(), example.height(), example.model(), tiny);
  EXPECT_THROW(RandomTargetPoses(tiny_f, kPattern, 1, 1), Error);
  EXPECT_THROW(TargetRenderer(tiny_f, kPattern), Error);
  EXPECT_THROW(RequireRenderableCamera(Camera(100000, 100000, example.model(), example.params())), Error);
  EXPECT_NO_THROW(RequireRenderableCamera(example));
}

// A hand-eye set with images: T_camera_target_i = (G_i X)^-1 C and corners projected.
struct ImageHandEye {
  std::vector<Detection> detections;
  std::vector<Rigid3> robot;
  Rigid3 X, C;
};

ImageHandEye MakeImageHandEye(const Camera& camera, int n, double noise_px) {
  SynthHandEyeOptions so;
  so.num_poses = n;
  so.rotation_noise_deg = 0;
  so.translation_noise = 0;
  const SynthHandEyeSet s = MakeSyntheticHandEye(so);
  ImageHandEye out;
  out.X = s.T_flange_camera;
  out.C = s.T_base_target;
  std::mt19937_64 rng(5);
  for (int i = 0; i < n; ++i) {
    const Rigid3 V = (s.poses.T_base_flange[i] * out.X).Inverse() * out.C;
    // The board's centre, not its corner, in front of the camera.
    out.detections.push_back(ProjectedDetection(camera, kPattern, V, noise_px, &rng, "img_" + std::to_string(i) + ".png"));
    out.robot.push_back(s.poses.T_base_flange[i]);
  }
  return out;
}

TEST(HandEyeCalibrationTest, CameraPosesFromImagesPairInFileOrderAndDropTheMissing) {
  const Camera camera = ExampleCamera();
  ImageHandEye set = MakeImageHandEye(camera, 8, 0.0);
  set.detections[2].found = false;
  set.detections[2].reason = "no board";
  set.detections[2].points.clear();
  const HandEyeImagePoses p = CameraPosesFromImages(camera, kPattern, set.detections, set.robot, "mm", "set");
  ASSERT_EQ(p.poses.T_base_flange.size(), 7u);
  ASSERT_EQ(p.left_out.size(), 1u);
  EXPECT_NE(p.left_out[0].find("img_2.png"), std::string::npos);
  // Pose 3 of the set is the third kept; its PnP pose is the truth (noise-free corners).
  const Rigid3 V3 = (set.robot[3] * set.X).Inverse() * set.C;
  EXPECT_LT((p.poses.T_camera_target[2].translation() - V3.translation()).norm(), 1e-6);
  EXPECT_TRUE(p.poses.T_base_flange[2].Matrix().isApprox(set.robot[3].Matrix()));
  EXPECT_THROW(CameraPosesFromImages(camera, kPattern, set.detections, set.robot, "m", "set"), Error);
  set.robot.pop_back();
  EXPECT_THROW(CameraPosesFromImages(camera, kPattern, set.detections, set.robot, "mm", "set"), Error);
}

TEST(HandEyeCalibrationTest, CornerRefinementRecoversTheTruth) {
  const Camera camera = ExampleCamera();
  const ImageHandEye set = MakeImageHandEye(camera, 12, 0.2);
  const HandEyeImagePoses p = CameraPosesFromImages(camera, kPattern, set.detections, set.robot, "mm", "set");
  HandEyeCalibrationOptions o;
  o.handeye.bootstrap_samples = 20;
  const HandEyeCalibration c = RunHandEyeCalibration(p.poses, o, &p);
  EXPECT_GT(c.reprojection_rms_px, 0.1);  // the corners' noise, 0.2 px a coordinate
  EXPECT_LT(c.reprojection_rms_px, 0.4);
  EXPECT_LT((c.result.X.translation() - set.X.translation()).norm(), 1.0);  // mm
  EXPECT_LT(AngleDeg(c.result.X, set.X), 0.1);
  ASSERT_TRUE(c.result.std_dev.available);
  EXPECT_NE(c.result.std_dev.method.find("refined on its corners"), std::string::npos);
  EXPECT_FALSE(c.elimination.done);
}

TEST(HandEyeCalibrationTest, OutlierEliminationIsTheExperimentsOptimumWithItsOwnDiagnostics) {
  SynthHandEyeOptions so;
  so.num_poses = 16;
  so.num_outliers = 2;
  const SynthHandEyeSet s = MakeSyntheticHandEye(so);
  HandEyeCalibrationOptions o;
  o.handeye.bootstrap_samples = 20;
  o.outliers = HandEyeOutliers::kPrecision;
  const HandEyeCalibration c = RunHandEyeCalibration(s.poses, o);
  ASSERT_TRUE(c.elimination.done);
  // The experiment's optimum (experiments/handeye_outliers.h), Park-Martin for the refined method.
  HandEyeOutlierOptions eo;
  eo.handeye = o.handeye;
  const HandEyeOutlierResult e = EliminateHandEyeOutliers(s.poses, eo);
  EXPECT_TRUE(c.result.X.Matrix().isApprox(e.X_after.Matrix(), 1e-12));
  EXPECT_EQ(c.elimination.movements.size(), e.kept_movements.size());
  EXPECT_DOUBLE_EQ(c.elimination.threshold, e.optimal_threshold);
  EXPECT_DOUBLE_EQ(c.elimination.var_sum_before, e.var_sum_before);
  // The diagnostics are X's own over every pose, recomputed here.
  EXPECT_NEAR(c.result.translation_variance_sum, VarSum(s.poses, o.handeye, c.result.X), 1e-9);
  EXPECT_LE(c.result.translation_variance_sum, c.elimination.var_sum_before + 1e-12);
  // Each kept pose is in a kept movement, and each kept movement's poses are kept.
  for (const auto& [i, j] : c.elimination.movements) {
    EXPECT_TRUE(std::count(c.elimination.poses.begin(), c.elimination.poses.end(), i));
    EXPECT_TRUE(std::count(c.elimination.poses.begin(), c.elimination.poses.end(), j));
  }
  ASSERT_TRUE(c.result.std_dev.available);
  EXPECT_NE(c.result.std_dev.method.find("kept movement pairs only"), std::string::npos);
  EXPECT_FALSE(c.result.std_dev_covariance.available);
  EXPECT_NE(c.MethodName().find("outlier elimination"), std::string::npos);
  EXPECT_LT((c.result.X.translation() - s.T_flange_camera.translation()).norm(), 10.0);  // mm, outliers in
}

TEST(StereoStartTest, ShiftedPairsAreRefusedAndTruePairsAgree) {
  const Camera left = ExampleCamera();
  const Camera right = ExampleCamera();
  const Rigid3 T_right_left = Rigid3::FromAxisAngle(Eigen::Vector3d(0, 0.05, 0), Eigen::Vector3d(-120, 0, 0));
  const auto poses = RandomTargetPoses(left, kPattern, 12, 4);
  std::mt19937_64 rng(2);
  std::vector<StereoPairObservations> pairs;
  for (size_t i = 0; i < poses.size(); ++i) {
    const Detection l = ProjectedDetection(left, kPattern, poses[i], 0.1, &rng, "l");
    const Detection r = ProjectedDetection(right, kPattern, T_right_left * poses[i], 0.1, &rng, "r");
    pairs.push_back({"l" + std::to_string(i), "r" + std::to_string(i), kPattern.Points(), l.points, r.points});
  }
  const StereoStartingCameras start = StartingCamerasForStereo(pairs, left.width(), left.height(), {});
  EXPECT_EQ(start.pairs_agreeing, 12u);
  EXPECT_NEAR(start.left.fx(), left.fx(), 20);
  EXPECT_EQ(StereoSide(pairs, false)[3].file, "r3");
  // Right views shifted by one: each pair's two views are of different moments.
  std::vector<StereoPairObservations> shifted = pairs;
  for (size_t i = 0; i < pairs.size(); ++i) shifted[i].right_points = pairs[(i + 1) % pairs.size()].right_points;
  EXPECT_THROW(StartingCamerasForStereo(shifted, left.width(), left.height(), {}), Error);
}

// Partial views of boards with ids (AprilGrid; ChArUco goes the same way), end to end on
// rendered images.
const Pattern kGrid = Pattern::Parse("aprilgrid:6x6:25mm:0.3");

// CommonPoints pairs the corners both detections hold, by id, whatever else each holds:
// each triple is the truth's projection of that id's board point in both cameras.
TEST(PartialViewsTest, CommonPointsMatchById) {
  const Camera left = ExampleCamera();
  const Camera right = ExampleCamera();
  const Rigid3 T_right_left = Rigid3::FromAxisAngle(Eigen::Vector3d(0, 0.05, 0), Eigen::Vector3d(-120, 0, 0));
  const Rigid3 pose = RandomTargetPoses(left, kGrid, 1, 9)[0];
  Detection l, r;
  for (int id = 0; id < kGrid.NumPoints(); ++id) {
    // Left: ids below 100, every third skipped; right: ids from 40, every fourth skipped.
    if (id < 100 && id % 3 != 0) {
      l.ids.push_back(id);
      l.points.push_back(left.Project(pose * kGrid.Point(id)));
    }
    if (id >= 40 && id % 4 != 0) {
      r.ids.push_back(id);
      r.points.push_back(right.Project(T_right_left * pose * kGrid.Point(id)));
    }
  }
  l.found = r.found = true;
  std::vector<Eigen::Vector3d> object;
  std::vector<Eigen::Vector2d> pl, pr;
  CommonPoints(kGrid, l, r, &object, &pl, &pr);
  int expected = 0;
  for (int id = 40; id < 100; ++id) expected += id % 3 != 0 && id % 4 != 0;
  ASSERT_EQ(static_cast<int>(object.size()), expected);
  for (size_t k = 0; k < object.size(); ++k) {
    EXPECT_LT((left.Project(pose * object[k]) - pl[k]).norm(), 1e-9);
    EXPECT_LT((right.Project(T_right_left * pose * object[k]) - pr[k]).norm(), 1e-9);
  }
  // Corners in one camera only are not paired.
  Detection none = r;
  none.ids = {101, 103};
  none.points.resize(2);
  CommonPoints(kGrid, l, none, &object, &pl, &pr);
  EXPECT_TRUE(object.empty());
}

// A rig from rendered pairs of partial views: DetectStereoPairs pairs the corners both
// cameras saw by id and reports pairs with too few; the rig against the truth.
TEST(PartialViewsTest, RigFromRenderedPartialAprilGridPairs) {
  const Camera left = ExampleCamera();
  const Camera right(1360, 1024, DistortionModel::kOpenCV5,
                     {2590.0, 2589.0, 672.0, 515.0, -0.12, 0.3, -0.0004, 0.0006, -0.8, 0, 0, 0});
  const Rigid3 T_right_left = Rigid3::FromAxisAngle(Eigen::Vector3d(0.01, -0.06, 0.004), Eigen::Vector3d(-80, 1.5, 2));
  PoseSamplingOptions po;
  po.min_visible_fraction = 0.4;
  po.max_tilt_deg = 40;
  const auto poses = RandomTargetPoses(left, kGrid, 14, 21, po);
  const TargetRenderer render_left(left, kGrid), render_right(right, kGrid);
  const std::string dir = testing::TempDir() + "/flexvi_partial_rig";
  std::filesystem::create_directories(dir);
  std::vector<std::pair<std::string, std::string>> files;
  for (size_t i = 0; i < poses.size(); ++i) {
    files.emplace_back(dir + "/l" + std::to_string(i) + ".png", dir + "/r" + std::to_string(i) + ".png");
    cv::imwrite(files.back().first, render_left.Render(poses[i], 0.8, 2.0, 10 + i));
    cv::imwrite(files.back().second, render_right.Render(T_right_left * poses[i], 0.8, 2.0, 50 + i));
  }
  DetectorOptions d;
  d.cache_dir = "";
  const StereoDetections det = DetectStereoPairs(files, kGrid, d);
  std::filesystem::remove_all(dir);
  ASSERT_GE(det.pairs.size(), 10u);
  int partial = 0;
  for (const auto& pair : det.pairs) {
    partial += static_cast<int>(pair.object_points.size()) < kGrid.NumPoints();
    EXPECT_GE(static_cast<int>(pair.object_points.size()), d.min_corners);
  }
  EXPECT_GE(partial, 5);
  for (const auto& [file, reason] : det.not_found) EXPECT_FALSE(reason.empty()) << file;
  const StereoStartingCameras start = StartingCamerasForStereo(det.pairs, det.width, det.height, {});
  StereoCalibrationOptions so;
  so.mono.compute_std_dev = false;
  const StereoCalibrationResult rig = CalibrateStereo(det.pairs, start.left, start.right, so);
  const double angle = AngleDeg(rig.T_right_left, T_right_left);
  const double shift = (rig.T_right_left.translation() - T_right_left.translation()).norm();
  std::printf("rig from %zu rendered AprilGrid pairs (%d partial): rms %.4f px, rotation off by %.4f deg, "
              "translation by %.3f mm (baseline %.3f mm, true %.3f)\n",
              det.pairs.size(), partial, rig.rms_px, angle, shift, rig.T_right_left.translation().norm(),
              T_right_left.translation().norm());
  EXPECT_LT(rig.rms_px, 0.1);
  EXPECT_LT(angle, 0.02);
  EXPECT_LT(shift, 0.5);
  EXPECT_NEAR(rig.left.fx(), left.fx(), 3.0);
  EXPECT_NEAR(rig.right.fx(), right.fx(), 3.0);
}

// Hand-eye from rendered images whose board runs out of view: the board (234 mm) is
// larger than what the camera sees at 500 mm (261 x 197 mm), off centre.
TEST(PartialViewsTest, HandEyeFromRenderedPartialAprilGridViews) {
  const Pattern grid = Pattern::Parse("aprilgrid:6x6:30mm:0.3");
  const Camera camera = ExampleCamera();
  SynthHandEyeOptions so;
  so.num_poses = 12;
  so.rotation_noise_deg = 0;
  so.translation_noise = 0;
  const SynthHandEyeSet s = MakeSyntheticHandEye(so);
  const TargetRenderer renderer(camera, grid);
  std::vector<Detection> detections;
  std::vector<Rigid3> robot;
  int partial = 0;
  for (int i = 0; i < so.num_poses; ++i) {
    // The synthetic target frame has z up, towards the camera: the AprilGrid's face.
    const Rigid3 V = (s.poses.T_base_flange[i] * s.T_flange_camera).Inverse() * s.T_base_target;
    Detection d = DetectInImage(renderer.Render(V, 0.8, 2.0, 70 + i), grid, {});
    d.file = "img_" + std::to_string(i) + ".png";
    if (d.found) partial += static_cast<int>(d.points.size()) < grid.NumPoints();
    detections.push_back(d);
    robot.push_back(s.poses.T_base_flange[i]);
  }
  const HandEyeImagePoses p = CameraPosesFromImages(camera, grid, detections, robot, "mm", "set");
  ASSERT_GE(p.poses.T_base_flange.size(), 10u);
  EXPECT_GE(partial, 8);
  HandEyeCalibrationOptions o;
  o.handeye.bootstrap_samples = 20;
  const HandEyeCalibration c = RunHandEyeCalibration(p.poses, o, &p);
  const double angle = AngleDeg(c.result.X, s.T_flange_camera);
  const double shift = (c.result.X.translation() - s.T_flange_camera.translation()).norm();
  std::printf("hand-eye from %zu rendered AprilGrid views (%d partial): reprojection rms %.4f px, X off by "
              "%.4f deg and %.3f mm\n", p.poses.T_base_flange.size(), partial, c.reprojection_rms_px, angle, shift);
  EXPECT_LT(c.reprojection_rms_px, 0.1);
  EXPECT_LT(angle, 0.02);
  EXPECT_LT(shift, 0.5);
}

TEST(CameraPipelineTest, ChoicesMapOntoTheSolverOptions) {
  CameraCalibrationChoices c;
  EXPECT_TRUE(c.ToOptions().estimate_board_warp);
  EXPECT_EQ(c.ToOptions().std_dev_options.method, StdDevMethod::kBootstrap);
  c.opencv_compatible = true;
  c.outlier_sigmas = 2.0;  // ignored: OpenCV's problem rejects no corners
  EXPECT_FALSE(c.ToOptions().estimate_board_warp);
  EXPECT_EQ(c.ToOptions().outlier_sigmas, MonoCalibrationOptions::OpenCVCompatible().outlier_sigmas);
  c.rational = true;
  c.std_dev_method = "covariance";
  EXPECT_EQ(c.ToOptions().model, DistortionModel::kRational8);
  EXPECT_EQ(c.ToOptions().std_dev_options.method, StdDevMethod::kCovariance);
  c.std_dev_method = "jackknife";
  EXPECT_THROW(c.ToOptions(), Error);
  c.std_dev_method = "bootstrap";
  c.bootstrap_samples = 5;
  EXPECT_THROW(c.ToOptions(), Error);
}

TEST(CameraPipelineTest, FromDetectionsRecoversTheCameraAndReportsTheImagesWithoutTarget) {
  const Camera truth = ExampleCamera();
  const auto poses = RandomTargetPoses(truth, kPattern, 12, 5);
  std::mt19937_64 rng(3);
  std::vector<Detection> detections;
  for (size_t i = 0; i < poses.size(); ++i)
    detections.push_back(ProjectedDetection(truth, kPattern, poses[i], 0.1, &rng, "img_" + std::to_string(i) + ".png"));
  Detection empty = detections.front();
  empty.file = "blank.png";
  empty.found = false;
  empty.points.clear();
  empty.reason = "no chessboard";
  detections.push_back(empty);
  CameraCalibrationChoices c;
  c.std_dev_method = "covariance";
  c.no_board_warp = true;
  const CameraCalibrationRun run = CalibrateCameraFromDetections(kPattern, detections, c.ToOptions());
  EXPECT_EQ(run.views.size(), 12u);
  ASSERT_EQ(run.skipped.size(), 1u);
  EXPECT_EQ(run.skipped[0].first, "blank.png");
  // Within 4 of its own std devs of the truth (the noise is the covariance's model).
  for (int i = 0; i < 4; ++i) {
    ASSERT_EQ(run.result.std_dev_status[i], StdDevStatus::kEstimated);
    EXPECT_LT(run.result.std_dev[i], 5.0);  // px: 12 views at 0.1 px
    EXPECT_NEAR(run.result.camera.params()[i], truth.params()[i], 4 * run.result.std_dev[i]) << IntrinsicNames()[i];
  }
  EXPECT_LT(run.result.rms_px, 0.2);
  EXPECT_GT(run.coverage.cells_covered, 0.0);
  EXPECT_FALSE(run.mixed.looks_mixed);
}

// Pairs of two cameras 120 mm apart seeing the board at once.
StereoDetections RigPairs(const Camera& left, const Camera& right, const Rigid3& T_right_left, int count) {
  const auto poses = RandomTargetPoses(left, kPattern, count, 4);
  std::mt19937_64 rng(2);
  StereoDetections d;
  d.width = left.width();
  d.height = left.height();
  for (size_t i = 0; i < poses.size(); ++i) {
    const Detection l = ProjectedDetection(left, kPattern, poses[i], 0.1, &rng, "l");
    const Detection r = ProjectedDetection(right, kPattern, T_right_left * poses[i], 0.1, &rng, "r");
    d.pairs.push_back({"l" + std::to_string(i), "r" + std::to_string(i), kPattern.Points(), l.points, r.points});
  }
  return d;
}

TEST(StereoPipelineTest, RecoversTheRigFromStartingCamerasOrKeptOnes) {
  const Camera left = ExampleCamera();
  Camera right = ExampleCamera();
  right.mutable_params()[0] += 15;  // a different focal length, so that left and right cannot be swapped
  const Rigid3 T_right_left = Rigid3::FromAxisAngle(Eigen::Vector3d(0, 0.05, 0), Eigen::Vector3d(-120, 0, 0));
  const StereoDetections d = RigPairs(left, right, T_right_left, 14);
  StereoCalibrationChoices c;
  c.std_dev_method = "covariance";
  const StereoCalibrationRun run = CalibrateStereoFromDetections(kPattern, d, c);
  EXPECT_EQ(run.pairs_compared, 14u);
  EXPECT_EQ(run.pairs_agreeing, 14u);
  EXPECT_NEAR(run.result.T_right_left.translation().norm(), 120.0, 0.5);
  EXPECT_NEAR(run.result.right.fx(), right.fx(), 3.0);
  EXPECT_TRUE(run.rectification.P2.allFinite());
  EXPECT_GT(run.left_coverage.cells_covered, 0.0);

  c.fix_intrinsics = true;
  EXPECT_THROW(CalibrateStereoFromDetections(kPattern, d, c), Error);  // no cameras to keep
  const StereoCalibrationRun kept = CalibrateStereoFromDetections(kPattern, d, c, FixedStereoCameras{left, right});
  EXPECT_EQ(kept.result.left.fx(), left.fx());
  EXPECT_EQ(kept.result.right.fx(), right.fx());
  EXPECT_EQ(kept.pairs_compared, 0u);
  EXPECT_NEAR(kept.result.T_right_left.translation().norm(), 120.0, 0.5);
  Camera other_size(left.width() + 10, left.height(), left.model(), left.params());
  EXPECT_THROW(CalibrateStereoFromDetections(kPattern, d, c, FixedStereoCameras{other_size, right}), Error);
  c.repeatable = true;
  EXPECT_THROW(c.Check(), Error);  // repeatable chooses the intrinsics itself
  StereoDetections two = d;
  two.pairs.resize(2);
  EXPECT_THROW(CalibrateStereoFromDetections(kPattern, two, StereoCalibrationChoices()), Error);
}

}  // namespace
}  // namespace flexvi
