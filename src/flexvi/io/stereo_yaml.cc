#include "flexvi/io/stereo_yaml.h"

#include <cmath>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include "flexvi/core/error.h"
#include "flexvi/io/camera_storage.h"
#include "flexvi/core/files.h"
#include "flexvi/core/text.h"
#include "flexvi/io/camera_yaml.h"
#include "flexvi/io/opencv_storage.h"

namespace flexvi {

namespace {

template <typename M>
cv::Mat ToMat(const M& m) {
  cv::Mat out;
  cv::eigen2cv(Eigen::MatrixXd(m), out);
  return out;
}

// Standard deviations of both cameras and the rig (docs/uncertainty.md): by std_dev_method,
// and the covariance's beside them; a figure without one names the reason.
void WriteStereoStdDev(cv::FileStorage& fs, const StereoCalibrationResult& r) {
  // R as its rotation vector (axis times angle, degrees) and |T|: the figures of rig_std_dev.
  fs << "R_rotation_vector_deg" << ToMat((r.T_right_left.AxisAngle() * 180 / M_PI).transpose());
  fs << "baseline" << r.T_right_left.translation().norm();
  fs << "converged" << static_cast<int>(r.converged);
  if (!r.converged) fs << "solver_message" << r.solver_message;
  if (!r.std_dev_method.empty()) {
    fs << "std_dev_method" << r.std_dev_method;
    const int n = 4 + NumDistortionCoefficients(r.left.model());
    for (const bool covariance : {false, true}) {
      const std::string suffix = covariance ? "_covariance" : "";
      WriteIntrinsicsStdDev(fs, "M1_D1_std_dev" + suffix, covariance ? r.left_std_dev_covariance : r.left_std_dev, n);
      WriteIntrinsicsStdDev(fs, "M2_D2_std_dev" + suffix, covariance ? r.right_std_dev_covariance : r.right_std_dev, n);
      const StdDevStatus status = covariance ? r.rig_std_dev_covariance_status : r.rig_std_dev_status;
      fs << "rig_std_dev" + suffix << "{";
      if (status == StdDevStatus::kEstimated) {
        const Eigen::Vector3d rot = covariance ? r.rotation_std_deg_covariance : r.rotation_std_deg;
        const Eigen::Vector3d t = covariance ? r.translation_std_covariance : r.translation_std;
        fs << "rotation_vector_deg" << ToMat(rot.transpose()) << "T" << ToMat(t.transpose());
        fs << "baseline" << (covariance ? r.baseline_std_covariance : r.baseline_std);
      } else {
        fs << "status" << StdDevStatusName(status);
      }
      fs << "}";
    }
  }
  if (!r.warnings.empty()) {
    fs << "warnings" << "[";
    for (const auto& w : r.warnings) fs << w;
    fs << "]";
  }
}

}  // namespace

std::string StereoToOpenCVYaml(const StereoCalibrationResult& r, const StereoRectification& rect,
                               const Pattern& pattern) {
  cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "image_width" << r.left.width() << "image_height" << r.left.height();
  fs << "M1" << ToMat(r.left.CameraMatrix()) << "D1" << cv::Mat(r.left.Distortion(), true).reshape(1, 1);
  fs << "M2" << ToMat(r.right.CameraMatrix()) << "D2" << cv::Mat(r.right.Distortion(), true).reshape(1, 1);
  fs << "R" << ToMat(r.T_right_left.RotationMatrix()) << "T" << ToMat(r.T_right_left.translation());
  fs << "E" << ToMat(r.E) << "F" << ToMat(r.F);
  fs << "R1" << ToMat(rect.R1) << "R2" << ToMat(rect.R2) << "P1" << ToMat(rect.P1) << "P2" << ToMat(rect.P2)
     << "Q" << ToMat(rect.Q);
  fs << "valid_roi1" << cv::Mat(std::vector<int>(rect.valid_left.begin(), rect.valid_left.end()), true).reshape(1, 1);
  fs << "valid_roi2" << cv::Mat(std::vector<int>(rect.valid_right.begin(), rect.valid_right.end()), true).reshape(1, 1);
  fs << "rms" << r.rms_px;
  fs << "unit" << pattern.unit;
  fs << "pattern" << pattern.ToString();
  fs << "distortion_model" << DistortionModelName(r.left.model());
  fs << "pairs_used" << r.pairs_used;
  fs << "board_warp" << cv::Mat(std::vector<double>{r.board_warp.x(), r.board_warp.y()}, true).reshape(1, 1);
  // The metric depth step (1: not applied), the calibration pairs' mean triangulated
  // neighbour-distance error before and after it (when it ran), why it was not applied,
  // and its cross-validation (held-out pairs, target unit).
  fs << "focal_scale" << r.focal_scale;
  if (r.metric_computed) fs << "metric_bias_before" << r.metric_bias_before << "metric_bias_after" << r.metric_bias_after;
  if (!r.metric_note.empty()) fs << "metric_note" << r.metric_note;
  if (!r.metric_cv.folds.empty()) {
    const MetricCrossValidation& cv = r.metric_cv;
    fs << "metric_cross_validation" << "{";
    fs << "folds" << static_cast<int>(cv.folds.size()) << "folds_helped" << cv.folds_helped;
    fs << "heldout_mae_with" << cv.mae_with << "heldout_mae_without" << cv.mae_without;
    fs << "heldout_bias_with" << cv.bias_with << "heldout_bias_without" << cv.bias_without;
    fs << "applied" << static_cast<int>(cv.helps);
    fs << "}";
  }
  WriteStereoStdDev(fs, r);
  return fs.releaseAndGetString();
}

double MetresPerUnit(const std::string& unit) {
  static const std::pair<const char*, double> kUnits[] = {{"um", 1e-6}, {"mm", 1e-3}, {"cm", 1e-2}, {"dm", 1e-1},
                                                          {"m", 1.0},   {"in", 0.0254}, {"ft", 0.3048}};
  for (const auto& [name, metres] : kUnits)
    if (unit == name) return metres;
  throw Error("the pattern's unit '" + unit +
              "' is not a length flexvi can convert to metres for ROS (um, mm, cm, dm, m, in, ft): "
              "give the spacing in one of them");
}

std::string StereoToRosCameraInfoYaml(const StereoRig& rig, const StereoRectification& rect, const std::string& unit,
                                      bool left_camera, const std::string& camera_name) {
  Eigen::Matrix<double, 3, 4> p = left_camera ? rect.P1 : rect.P2;
  p.col(3) *= MetresPerUnit(unit);  // fx' * T' in the pattern's unit -> metres
  return CameraToRosCameraInfoYaml(left_camera ? rig.left : rig.right, camera_name, left_camera ? rect.R1 : rect.R2, p);
}

StereoRig ParseStereoRig(const std::string& text, const std::string& source, std::string* unit) {
  const cv::FileStorage fs = OpenStorage(text, source);
  bool has_w = false, has_h = false;
  const int width = ReadStorageInt(fs, "image_width", 1, kMaxImageSide, source, &has_w);
  const int height = ReadStorageInt(fs, "image_height", 1, kMaxImageSide, source, &has_h);
  Require(has_w && has_h, Quote(source) + " has no image_width/image_height");
  StereoRig rig;
  rig.left = CameraFromStorage(fs, "M1", "D1", width, height, source);
  rig.right = CameraFromStorage(fs, "M2", "D2", width, height, source);
  const Eigen::Matrix3d r = ReadStorageMatrix(fs, "R", 3, 3, source);
  Eigen::MatrixXd t = ReadStorageMatrix(fs, "T", -1, -1, source);
  Require(t.size() == 3, Quote(source) + ": T must hold 3 numbers (the translation of the right camera)");
  const Eigen::Vector3d te(t(0), t(1), t(2));
  Require(te.norm() > 0 && te.norm() < 1e9,
          Quote(source) + ": T (the baseline) is " + (te.norm() > 0 ? "over 1e9" : "zero") +
              ": a stereo rig needs two cameras apart; recalibrate it");
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = r;
  m.topRightCorner<3, 1>() = te;
  try {
    rig.T_right_left = Rigid3::FromMatrix(m);
  } catch (const Error& e) {
    throw Error(Quote(source) + " R and T: " + e.what());
  }
  const std::string u = ReadStorageWord(fs, "unit", source);
  if (unit) *unit = u.empty() ? "mm" : u;
  return rig;
}

StereoRig ReadStereoRig(const std::string& path, std::string* unit) {
  Require(PathExists(path), "stereo file " + Quote(path) + " does not exist");
  return ParseStereoRig(ReadFile(path, kCalibrationFile), path, unit);
}

}  // namespace flexvi
