#include "flexvi/io/camera_yaml.h"

#include <cmath>
#include <ctime>
#include <sstream>

#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include "flexvi/core/error.h"
#include "flexvi/io/camera_storage.h"
#include "flexvi/core/files.h"
#include "flexvi/core/text.h"
#include "flexvi/io/opencv_storage.h"

namespace flexvi {

namespace {

cv::Mat CameraMatrixMat(const Camera& camera) {
  cv::Mat k;
  cv::eigen2cv(Eigen::Matrix3d(camera.CameraMatrix()), k);
  return k;
}

cv::Mat DistortionMat(const Camera& camera) {
  const std::vector<double> d = camera.Distortion();
  return cv::Mat(d, true).reshape(1, static_cast<int>(d.size()));
}

void WriteCamera(cv::FileStorage& fs, const Camera& camera) {
  fs << "image_width" << camera.width();
  fs << "image_height" << camera.height();
  fs << "camera_matrix" << CameraMatrixMat(camera);
  fs << "distortion_coefficients" << DistortionMat(camera);
  fs << "distortion_model" << DistortionModelName(camera.model());
}

std::string TimeStamp() {
  std::time_t now = std::time(nullptr);
  char buf[64];
  std::strftime(buf, sizeof(buf), "%Y-%m-%d %H:%M:%S", std::localtime(&now));
  return buf;
}

}  // namespace

std::string CameraToOpenCVYaml(const Camera& camera) {
  cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  WriteCamera(fs, camera);
  return fs.releaseAndGetString();
}

std::string EstimatedCameraToOpenCVYaml(const Camera& camera, const Pattern& pattern, const std::string& method,
                                        const std::vector<double>& std_dev, const std::string& std_dev_method) {
  cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "calibration_time" << TimeStamp();
  fs << "method" << method;
  fs << "board_width" << pattern.columns << "board_height" << pattern.rows << "square_size" << pattern.spacing;
  fs << "pattern" << pattern.ToString() << "unit" << pattern.unit;
  WriteCamera(fs, camera);
  std::vector<double> sd = std_dev;
  sd.resize(4 + NumDistortionCoefficients(camera.model()));
  fs << "intrinsics_std_dev" << cv::Mat(sd, true);
  fs << "std_dev_method" << std_dev_method;
  return fs.releaseAndGetString();
}

std::string CameraCalibrationToOpenCVYaml(const MonoCalibrationResult& r, const Pattern& pattern) {
  cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "calibration_time" << TimeStamp();
  fs << "nr_of_frames" << static_cast<int>(r.views.size());
  fs << "board_width" << pattern.columns;
  fs << "board_height" << pattern.rows;
  fs << "square_size" << pattern.spacing;
  fs << "pattern" << pattern.ToString();
  fs << "unit" << pattern.unit;
  WriteCamera(fs, r.camera);
  fs << "avg_reprojection_error" << r.rms_px;
  std::vector<double> per_view;
  for (const auto& v : r.views) per_view.push_back(v.rms_px);
  fs << "per_view_reprojection_errors" << cv::Mat(per_view, true);
  // The std devs the tool stands behind, their method, and the covariance's beside them
  // (docs/uncertainty.md).
  const int n = 4 + NumDistortionCoefficients(r.camera.model());
  if (!r.std_dev_method.empty()) fs << "std_dev_method" << r.std_dev_method;
  WriteIntrinsicsStdDev(fs, "std_dev", r.StdDev(), n);
  WriteIntrinsicsStdDev(fs, "std_dev_covariance", r.StdDevCovariance(), n);
  if (r.board_warp_estimated) {
    fs << "board_warp" << cv::Mat(std::vector<double>{r.board_warp.x(), r.board_warp.y()}, true);
    if (!r.std_dev_method.empty()) {
      fs << "board_warp_std_dev" << cv::Mat(std::vector<double>{r.board_warp_std.x(), r.board_warp_std.y()}, true);
      fs << "board_warp_std_dev_covariance"
         << cv::Mat(std::vector<double>{r.board_warp_std_covariance.x(), r.board_warp_std_covariance.y()}, true);
    }
  }
  fs << "rejected_corners" << static_cast<int>(r.rejected_points.size());
  fs << "converged" << static_cast<int>(r.converged);
  if (!r.converged) fs << "solver_message" << r.solver_message;
  if (!r.warnings.empty()) {
    fs << "warnings" << "[";
    for (const auto& w : r.warnings) fs << w;
    fs << "]";
  }
  return fs.releaseAndGetString();
}

void WriteIntrinsicsStdDev(cv::FileStorage& fs, const std::string& key, const IntrinsicsStdDev& sd, int count) {
  fs << key << "{";
  for (int i = 0; i < count; ++i) {
    fs << IntrinsicNames()[i];
    if (sd.status[i] == StdDevStatus::kEstimated) {
      fs << sd.value[i];
    } else {
      fs << StdDevStatusName(sd.status[i]);
    }
  }
  fs << "}";
}

Camera CameraFromStorage(const cv::FileStorage& fs, const std::string& k_key, const std::string& d_key,
                         int width, int height, const std::string& source) {
  const Eigen::MatrixXd k = ReadStorageMatrix(fs, k_key, 3, 3, source);
  Require(k(1, 0) == 0 && k(2, 0) == 0 && k(2, 1) == 0 && k(2, 2) == 1,
          Quote(source) + ": " + k_key + " is not a camera matrix (its last row must be 0 0 1, below the "
                                          "diagonal 0): check the file");
  Require(std::abs(k(0, 1)) <= 1e-6 * std::abs(k(0, 0)),
          Quote(source) + ": " + k_key + " has a skew (row 0, column 1); flexvi's camera model has none");
  // Under a pixel a focal length has no meaning (1e-320 gave NaN maps), as synth refuses.
  Require(k(0, 0) >= 1 && k(1, 1) >= 1 && k(0, 0) < 1e7 && k(1, 1) < 1e7 && std::abs(k(0, 1)) < 1e7 &&
              std::abs(k(0, 2)) < 1e7 && std::abs(k(1, 2)) < 1e7,
          Quote(source) + ": " + k_key + " has a focal length under 1 pixel or entries over 1e7 pixels");
  const Eigen::MatrixXd d = ReadStorageMatrix(fs, d_key, -1, -1, source);
  Require(d.rows() == 1 || d.cols() == 1, Quote(source) + ": " + d_key + " must be one row or one column");
  Require(d.size() == 4 || d.size() == 5 || d.size() == 8,
          Quote(source) + ": " + d_key + " has " + std::to_string(d.size()) +
              " coefficients; flexvi reads 4, 5 or 8 (OpenCV order k1 k2 p1 p2 [k3 [k4 k5 k6]])");
  Require(d.cwiseAbs().maxCoeff() < 1e6, Quote(source) + ": " + d_key + " holds a coefficient over 1e6");
  const std::vector<double> dist(d.data(), d.data() + d.size());
  return Camera::FromOpenCV(width, height, Eigen::Matrix3d(k), dist);
}

Camera ParseOpenCVCamera(const std::string& text, const std::string& source) {
  const cv::FileStorage fs = OpenStorage(text, source);
  bool has_w = false, has_h = false;
  const int width = ReadStorageInt(fs, "image_width", 1, kMaxImageSide, source, &has_w);
  const int height = ReadStorageInt(fs, "image_height", 1, kMaxImageSide, source, &has_h);
  Require(has_w && has_h, Quote(source) + " has no image_width/image_height");
  // The stereo file's keys (M1/D1) are accepted as well, for the left camera.
  const bool stereo = fs["camera_matrix"].empty() && !fs["M1"].empty();
  return CameraFromStorage(fs, stereo ? "M1" : "camera_matrix", stereo ? "D1" : "distortion_coefficients",
                           width, height, source);
}

Camera ReadOpenCVCamera(const std::string& path) {
  Require(PathExists(path), "camera file " + Quote(path) + " does not exist");
  return ParseOpenCVCamera(ReadFile(path, kCalibrationFile), path);
}

std::string CameraToRosCameraInfoYaml(const Camera& c, const std::string& name) {
  Eigen::Matrix<double, 3, 4> p = Eigen::Matrix<double, 3, 4>::Zero();
  p.leftCols<3>() = c.CameraMatrix();
  return CameraToRosCameraInfoYaml(c, name, Eigen::Matrix3d::Identity(), p);
}

std::string CameraToRosCameraInfoYaml(const Camera& c, const std::string& name, const Eigen::Matrix3d& rectification,
                                      const Eigen::Matrix<double, 3, 4>& projection) {
  std::ostringstream s;
  s.precision(17);
  auto row = [&](const std::vector<double>& v) {
    s << "[";
    for (size_t i = 0; i < v.size(); ++i) s << (i ? ", " : "") << v[i];
    s << "]\n";
  };
  auto matrix = [&](const Eigen::MatrixXd& m) {
    s << "\n  rows: " << m.rows() << "\n  cols: " << m.cols() << "\n  data: ";
    std::vector<double> v;
    for (int r = 0; r < m.rows(); ++r)
      for (int k = 0; k < m.cols(); ++k) v.push_back(m(r, k));
    row(v);
  };
  s << "image_width: " << c.width() << "\nimage_height: " << c.height() << "\ncamera_name: " << name
    << "\ncamera_matrix:";
  matrix(c.CameraMatrix());
  const auto d = c.Distortion();
  s << "distortion_model: " << DistortionModelName(c.model()) << "\ndistortion_coefficients:";
  matrix(Eigen::Map<const Eigen::RowVectorXd>(d.data(), static_cast<Eigen::Index>(d.size())));
  s << "rectification_matrix:";
  matrix(rectification);
  s << "projection_matrix:";
  matrix(projection);
  return s.str();
}

}  // namespace flexvi
