#include "flexvi/testing/opencv_reference.h"

#include <chrono>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

namespace flexvi {

int OpenCVCalibrationFlags(const MonoCalibrationOptions& o) {
  int flags = 0;
  if (o.fix_principal_point) flags |= cv::CALIB_FIX_PRINCIPAL_POINT;
  if (o.fix_aspect_ratio) flags |= cv::CALIB_FIX_ASPECT_RATIO;
  if (o.zero_tangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  if (o.fix_k3) flags |= cv::CALIB_FIX_K3;
  if (o.model == DistortionModel::kRational8) flags |= cv::CALIB_RATIONAL_MODEL;
  return flags;
}

OpenCVCalibration CalibrateWithOpenCV(const std::vector<ViewObservations>& views, int w, int h,
                                      int flags) {
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> img;
  for (const auto& v : views) {
    obj.emplace_back();
    img.emplace_back();
    for (size_t i = 0; i < v.object_points.size(); ++i) {
      obj.back().emplace_back(v.object_points[i].x(), v.object_points[i].y(), v.object_points[i].z());
      img.back().emplace_back(v.image_points[i].x(), v.image_points[i].y());
    }
  }
  cv::Mat k = cv::Mat::eye(3, 3, CV_64F), d, sd, se, pe;
  std::vector<cv::Mat> rv, tv;
  OpenCVCalibration r;
  const auto t0 = std::chrono::steady_clock::now();
  r.rms = cv::calibrateCamera(obj, img, cv::Size(w, h), k, d, rv, tv, sd, se, pe, flags);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  cv::cv2eigen(k, r.camera_matrix);
  r.distortion.assign(d.begin<double>(), d.end<double>());
  r.std_dev.assign(sd.begin<double>(), sd.end<double>());
  return r;
}

OpenCVStereoCalibration StereoCalibrateWithOpenCV(const std::vector<StereoPairObservations>& pairs,
                                                  int w, int h, bool refine) {
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> il, ir;
  for (const auto& p : pairs) {
    obj.emplace_back();
    il.emplace_back();
    ir.emplace_back();
    for (size_t i = 0; i < p.object_points.size(); ++i) {
      obj.back().emplace_back(p.object_points[i].x(), p.object_points[i].y(), p.object_points[i].z());
      il.back().emplace_back(p.left_points[i].x(), p.left_points[i].y());
      ir.back().emplace_back(p.right_points[i].x(), p.right_points[i].y());
    }
  }
  const cv::Size size(w, h);
  cv::Mat k1, d1, k2, d2, r, t, e, f;
  std::vector<cv::Mat> rv, tv;
  cv::calibrateCamera(obj, il, size, k1, d1, rv, tv);
  cv::calibrateCamera(obj, ir, size, k2, d2, rv, tv);
  auto camera = [&](const cv::Mat& k, const cv::Mat& d) {
    Eigen::Matrix3d ke;
    cv::cv2eigen(k, ke);
    return Camera::FromOpenCV(w, h, ke, std::vector<double>(d.begin<double>(), d.end<double>()));
  };
  OpenCVStereoCalibration out;
  out.left_start = camera(k1, d1);
  out.right_start = camera(k2, d2);
  out.rms = cv::stereoCalibrate(obj, il, ir, k1, d1, k2, d2, size, r, t, e, f,
                                refine ? cv::CALIB_USE_INTRINSIC_GUESS : cv::CALIB_FIX_INTRINSIC);
  Eigen::Matrix3d re;
  Eigen::Vector3d te;
  cv::cv2eigen(r, re);
  cv::cv2eigen(t, te);
  out.rig = {camera(k1, d1), camera(k2, d2), Rigid3(re, te)};
  return out;
}

}  // namespace flexvi
