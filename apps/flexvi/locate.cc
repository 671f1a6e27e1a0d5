// flexvi locate: the pose of a target fixed in the cell (a feeder, a fixture) from one
// image and the camera's intrinsics: T_camera_target, its reprojection error, and the
// homography of the target plane.
#include <iostream>
#include <memory>

#include <Eigen/Core>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common.h"
#include "flexvi/core/finite_check.h"
#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/output_set.h"
#include "flexvi/io/camera_yaml.h"

namespace flexvi::app {

namespace {

struct LocateArgs {
  std::string camera;
  DetectionArgs detection;
  std::string output;
  bool json = false;
};

void Run(const LocateArgs& a) {
  OutputSet outputs;
  if (!a.output.empty()) outputs.AddFile(a.output);
  const Camera camera = ReadOpenCVCamera(a.camera);
  const Pattern pattern = Pattern::Parse(a.detection.pattern);
  const auto detections = DetectAll(a.detection, pattern);
  Require(detections.size() == 1, "give one image (the glob matches " + std::to_string(detections.size()) + ")");
  const Detection& d = detections[0];
  Require(d.width == camera.width() && d.height == camera.height(), "the image is not the camera file's size");
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (int i = 0; i < pattern.NumPoints(); ++i) {
    const auto p = pattern.Point(i);
    obj.emplace_back(p.x(), p.y(), 0);
    img.emplace_back(d.points[i].x(), d.points[i].y());
  }
  cv::Mat k;
  cv::eigen2cv(Eigen::Matrix3d(camera.CameraMatrix()), k);
  cv::Vec3d rvec, tvec;
  cv::solvePnP(obj, img, k, camera.Distortion(), rvec, tvec, false, cv::SOLVEPNP_IPPE);
  cv::solvePnP(obj, img, k, camera.Distortion(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
  const Rigid3 T = Rigid3::FromAxisAngle(Eigen::Vector3d(rvec[0], rvec[1], rvec[2]), Eigen::Vector3d(tvec[0], tvec[1], tvec[2]));
  double sq = 0;
  for (int i = 0; i < pattern.NumPoints(); ++i) sq += (camera.Project(T * pattern.Point(i)) - d.points[i]).squaredNorm();
  const double rms = std::sqrt(sq / pattern.NumPoints());
  // Homography from the target plane (x, y in the target unit) to undistorted pixels.
  std::vector<cv::Point2d> plane, ideal;
  for (int i = 0; i < pattern.NumPoints(); ++i) {
    const Eigen::Vector2d xy = camera.Unproject(d.points[i]);
    plane.emplace_back(obj[i].x, obj[i].y);
    ideal.emplace_back(camera.fx() * xy.x() + camera.cx(), camera.fy() * xy.y() + camera.cy());
  }
  cv::Mat h = cv::findHomography(plane, ideal);
  Eigen::Matrix3d he;
  cv::cv2eigen(h, he);
  const Eigen::Vector4d q = T.QuaternionXyzw();
  nlohmann::json j = {{"T_camera_target", MatrixJson(T.Matrix())},
                      {"translation", {T.translation().x(), T.translation().y(), T.translation().z()}},
                      {"quaternion_xyzw", {q[0], q[1], q[2], q[3]}},
                      {"unit", pattern.unit},
                      {"rms_px", rms},
                      {"homography_target_to_undistorted_px", MatrixJson(he)},
                      {"image", d.file}};
  const std::string text = FiniteJsonText(j) + "\n";
  if (!a.output.empty()) outputs.Write(a.output, text);
  outputs.Commit();
  if (a.json) {
    std::cout << FiniteJsonText(j) << "\n";
    return;
  }
  const Eigen::Matrix4d m = T.Matrix();
  std::printf("T_camera_target (%s), reprojection RMS %.4f px:\n", pattern.unit.c_str(), rms);
  for (int i = 0; i < 4; ++i) std::printf("  %12.6f %12.6f %12.6f %12.4f\n", m(i, 0), m(i, 1), m(i, 2), m(i, 3));
}

}  // namespace

void AddLocate(CLI::App* app) {
  auto args = std::make_shared<LocateArgs>();
  auto* cmd = app->add_subcommand("locate", "pose of a fixed target from one image");
  cmd->add_option("--camera", args->camera, "OpenCV YAML camera file")->required();
  args->detection.Add(cmd);
  cmd->add_option("-o,--output", args->output, "JSON file to write");
  cmd->add_flag("--json", args->json, "one JSON object on stdout");
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
