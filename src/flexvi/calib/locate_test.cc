// The pose of a fixed target from one image (locate.h) against the truth of projected
// corners.
#include "flexvi/calib/locate.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "flexvi/core/error.h"
#include "flexvi/synth/projected_views.h"
#include "flexvi/synth/render.h"

namespace flexvi {
namespace {

const Pattern kPattern = Pattern::Parse("chessboard:9x7:20");

TEST(LocateTest, PoseOfTheTargetAgainstTheTruth) {
  const Camera camera = ExampleCamera();
  const Rigid3 truth = RandomTargetPoses(camera, kPattern, 1, 7)[0];
  std::mt19937_64 rng(3);
  const TargetLocation loc = LocateTarget(camera, kPattern, ProjectedDetection(camera, kPattern, truth, 0.1, &rng, "a.png"));
  EXPECT_LT((loc.T_camera_target.translation() - truth.translation()).norm(), 0.5);  // mm, at 450-900 mm
  EXPECT_LT(RotationAngleBetween(loc.T_camera_target, truth) * 180 / M_PI, 0.05);
  EXPECT_GT(loc.rms_px, 0.05);  // the noise's RMS over 2 coordinates is 0.14 px, less the fit's 6 dof
  EXPECT_LT(loc.rms_px, 0.2);
  // The homography maps the target plane to undistorted pixels: point 10 lands where the
  // pinhole model puts it.
  const Eigen::Vector3d p = truth * kPattern.Point(10);
  const Eigen::Vector3d h = loc.homography_target_to_undistorted_px * Eigen::Vector3d(kPattern.Point(10).x(), kPattern.Point(10).y(), 1);
  EXPECT_NEAR(h.x() / h.z(), camera.fx() * p.x() / p.z() + camera.cx(), 0.5);
  EXPECT_NEAR(h.y() / h.z(), camera.fy() * p.y() / p.z() + camera.cy(), 0.5);
  Detection missing;
  missing.file = "b.png";
  missing.reason = "not found";
  EXPECT_THROW(LocateTarget(camera, kPattern, missing), Error);
}

// Cameras whose projection says nothing about the image (cx = -1e6 gave an RMS of 2e13 px
// and exit 0), and points that do not fit the camera, are refused.
TEST(LocateTest, CameraOrPointsThatDoNotFitAreRefused) {
  const Camera camera = ExampleCamera();
  const Rigid3 truth = RandomTargetPoses(camera, kPattern, 1, 7)[0];
  std::mt19937_64 rng(3);
  const Detection d = ProjectedDetection(camera, kPattern, truth, 0.1, &rng, "a.png");
  auto far = camera.params();
  far[2] = -1e6;
  const Camera far_camera(camera.width(), camera.height(), camera.model(), far);
  try {
    LocateTarget(far_camera, kPattern, d);
    ADD_FAILURE() << "cx = -1e6 was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("principal point (-1e+06, 506) is far outside"), std::string::npos) << e.what();
  }
  Detection shuffled = d;
  std::reverse(shuffled.points.begin(), shuffled.points.begin() + 20);
  try {
    LocateTarget(camera, kPattern, shuffled);
    ADD_FAILURE() << "points in the wrong order were accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("do not fit the camera: reprojection RMS"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace flexvi
