#include "flexvi/synth/render.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/finite_check.h"
#include "flexvi/image/image_codec.h"
#include "flexvi/target/aprilgrid.h"
#include "flexvi/target/charuco.h"

namespace flexvi {

namespace {
constexpr double kPixelsPerSpacing = 48.0;
constexpr double kMarginSpacings = 1.5;  // white border around the pattern
constexpr int kBlack = 30, kWhite = 220, kBackground = 90;

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.4g", v);
  return buf;
}
}  // namespace

void PoseSamplingOptions::Check() const {
  Require(min_distance > 0 && max_distance >= min_distance, "pose distances must be 0 < min <= max");
  Require(max_tilt_deg >= 0 && max_tilt_deg < 80, "tilt must be in [0, 80) degrees");
  Require(max_roll_deg >= 0 && max_roll_deg < 45, "roll must be within 0..45 degrees");
  Require(min_visible_fraction > 0 && min_visible_fraction <= 1, "the visible fraction must be in (0, 1]");
  Require(max_distance <= 1e6, "pose distances must be at most 1e6 (target unit)");
  Require(margin_px >= 0 && margin_px <= 1e4, "the margin must be in [0, 1e4] pixels");
}

void RequireRenderableCamera(const Camera& camera) {
  const double pixels = static_cast<double>(camera.width()) * camera.height();
  Require(camera.width() >= 32 && camera.height() >= 32 && pixels <= kMaxRenderPixels,
          "cannot render through a camera of " + std::to_string(camera.width()) + "x" + std::to_string(camera.height()) +
              " pixels: synthetic images are 32x32 to " + std::to_string(static_cast<int>(kMaxRenderPixels / 1e6)) +
              " megapixels");
  // A focal length under a pixel sees the target as a dot at any distance (and
  // projections overflow: 1e-100 px gave null coordinates in the ground truth).
  Require(camera.fx() >= 1 && camera.fy() >= 1,
          "cannot render through a camera with focal lengths fx = " + Num(camera.fx()) + ", fy = " + Num(camera.fy()) +
              " pixels: they must be at least 1 pixel");
}

Camera ExampleCamera() {
  return Camera(1360, 1024, DistortionModel::kOpenCV5,
                {2600.0, 2598.0, 684.0, 506.0, -0.15, 0.45, 0.0008, -0.0005, -1.2, 0, 0, 0});
}

std::vector<Rigid3> RandomTargetPoses(const Camera& camera, const Pattern& pattern, int count,
                                      uint64_t seed, const PoseSamplingOptions& options) {
  options.Check();
  RequireRenderableCamera(camera);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0, 1), u11(-1, 1);
  const auto points = pattern.Points();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : points) centre += p;
  centre /= points.size();
  std::vector<Rigid3> poses;
  const double deg = M_PI / 180.0;
  for (int attempt = 0; poses.size() < static_cast<size_t>(count); ++attempt) {
    Require(attempt < 1000 * count,
            "cannot place the target inside the image: lower the distance range or the tilt");
    const double z = options.min_distance + u01(rng) * (options.max_distance - options.min_distance);
    const bool partial = options.min_visible_fraction < 1;
    const double spread = partial ? 0.5 : 0.35;
    const Eigen::Vector2d pixel(camera.width() * (0.5 + spread * u11(rng)),
                                camera.height() * (0.5 + spread * u11(rng)));
    const Eigen::Vector2d xy((pixel.x() - camera.cx()) / camera.fx(),
                             (pixel.y() - camera.cy()) / camera.fy());
    Eigen::Matrix3d r =
        (Eigen::AngleAxisd(u11(rng) * options.max_roll_deg * deg, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(u11(rng) * options.max_tilt_deg * deg, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(u11(rng) * options.max_tilt_deg * deg, Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
    // A board seen from +z (Kalibr's AprilGrid: y up the print) is turned about its x axis
    // so that the camera faces its print, upright.
    if (pattern.FaceTowardsPlusZ()) r = r * Eigen::Vector3d(1, -1, -1).asDiagonal();
    const Eigen::Vector3d target_centre_in_camera(xy.x() * z, xy.y() * z, z);
    const Rigid3 pose(r, target_centre_in_camera - r * centre);
    bool inside = true;
    if (partial) {
      int visible = 0;
      for (int i = 0; i < pattern.NumPoints() && inside; ++i) {
        const Eigen::Vector3d pc = pose * points[i];
        if (pc.z() <= 0) { inside = false; break; }
        const Eigen::Vector2d px = camera.Project(pc);
        const double m = options.margin_px;
        visible += px.allFinite() && px.x() >= m && px.y() >= m && px.x() <= camera.width() - 1 - m &&
                   px.y() <= camera.height() - 1 - m;
      }
      if (inside && visible >= options.min_visible_fraction * pattern.NumPoints()) poses.push_back(pose);
      continue;
    }
    for (int i = 0; i < pattern.NumPoints() && inside; ++i) {
      // Also keep the target's outer squares in view.
      for (double dx : {-1.0, 1.0})
        for (double dy : {-1.0, 1.0}) {
          const Eigen::Vector3d pc = pose * (points[i] + pattern.spacing * Eigen::Vector3d(dx, dy, 0));
          if (pc.z() <= 0) { inside = false; break; }
          const Eigen::Vector2d px = camera.Project(pc);
          const double m = options.margin_px;
          // Written so that NaN (a projection that overflowed) is outside.
          if (!(px.allFinite() && px.x() >= m && px.y() >= m && px.x() <= camera.width() - 1 - m &&
                px.y() <= camera.height() - 1 - m))
            inside = false;
        }
    }
    if (inside) poses.push_back(pose);
  }
  return poses;
}

TargetRenderer::TargetRenderer(const Camera& camera, const Pattern& pattern)
    : camera_(camera), pattern_(pattern),
      // AprilGrid: 6 texels a module of its tags, so that every edge falls between texels
      // where the gap is a whole number of modules (Kalibr's 0.3: 3 modules).
      pixels_per_unit_((pattern.kind == PatternKind::kAprilGrid ? 60.0 : kPixelsPerSpacing) / pattern.spacing) {
  RequireRenderableCamera(camera);
  // The target's face. Texture pixel (u, v) shows the target point
  // ((u + 0.5) / ppu - offset, (v + 0.5) / ppu - offset), so square edges fall between
  // texture pixels and interpolation does not shift them.
  const double s = pattern.spacing;
  const double extent_x = (pattern.kind == PatternKind::kCirclesAsymmetric ? 2 * pattern.columns : pattern.columns) * s;
  const double offset = kMarginSpacings * s + s;
  // OpenCV's warps take images under 32767 pixels a side (SHRT_MAX): a board of many
  // squares is refused here, in double, before any int or OpenCV sees its size.
  const double tw_px = std::ceil((extent_x + 2 * offset) * pixels_per_unit_);
  const double th_px = std::ceil((pattern.rows * s + 2 * offset) * pixels_per_unit_);
  Require(tw_px < 32767 && th_px < 32767,
          "the pattern " + pattern.ToString() + " has too many squares to render (" +
              std::to_string(static_cast<long long>(tw_px)) + " x " + std::to_string(static_cast<long long>(th_px)) +
              " texture pixels, at most 32766 a side): give a board of fewer squares (at most about 600 a side)");
  const int tw = static_cast<int>(tw_px), th = static_cast<int>(th_px);
  texture_ = cv::Mat(th, tw, CV_8U, cv::Scalar(kWhite));
  if (pattern.kind == PatternKind::kCharuco) {
    // OpenCV's drawing of the board, kPixelsPerSpacing a square, its frame's origin (the
    // board's outer corner) offset * ppu texture pixels in: square edges between pixels.
    const int ppu = static_cast<int>(kPixelsPerSpacing);
    const cv::Mat board = DrawCharucoBoard(pattern, ppu, 0);
    const int in = static_cast<int>(std::lround(offset * pixels_per_unit_));
    texture_ = cv::Mat(board.rows + 2 * in, board.cols + 2 * in, CV_8U, cv::Scalar(255));
    board.copyTo(texture_(cv::Rect(in, in, board.cols, board.rows)));
    // The same grey levels as the chessboard's.
    texture_.convertTo(texture_, CV_8U, (kWhite - kBlack) / 255.0, kBlack);
  }
  if (pattern.kind == PatternKind::kAprilGrid) {
    // Texture rows follow the board's y (the renderer's homography maps them), so the
    // texture is the print upside down; edges inside a texel are shaded by coverage.
    const int in = static_cast<int>(std::lround(offset * pixels_per_unit_));
    const BoardRect e = AprilGridExtent(pattern);
    const int w = static_cast<int>(std::ceil(e.x1 * pixels_per_unit_)) + 2 * in;
    const int h = static_cast<int>(std::ceil(e.y1 * pixels_per_unit_)) + 2 * in;
    texture_ = cv::Mat(h, w, CV_8U, cv::Scalar(kWhite));
    FillAprilGrid(pattern, pixels_per_unit_, offset * pixels_per_unit_, offset * pixels_per_unit_, kBlack, &texture_);
  }
  for (int v = 0; v < th && pattern.kind != PatternKind::kCharuco && pattern.kind != PatternKind::kAprilGrid; ++v) {
    auto* row = texture_.ptr<uint8_t>(v);
    for (int u = 0; u < tw; ++u) {
      const double x = (u + 0.5) / pixels_per_unit_ - offset;
      const double y = (v + 0.5) / pixels_per_unit_ - offset;
      if (pattern.kind == PatternKind::kChessboard) {
        if (x < -s || y < -s || x > pattern.columns * s || y > pattern.rows * s) continue;
        const long i = static_cast<long>(std::floor(x / s)), j = static_cast<long>(std::floor(y / s));
        if (((i + j) % 2 + 2) % 2 == 0) row[u] = kBlack;
      } else {
        // Circles of diameter half the spacing at the pattern points.
        const double r = 0.25 * s;
        for (int k = 0; k < pattern.NumPoints(); ++k) {
          const Eigen::Vector3d c = pattern.Point(k);
          if (std::abs(c.x() - x) < r && std::abs(c.y() - y) < r &&
              (c.x() - x) * (c.x() - x) + (c.y() - y) * (c.y() - y) < r * r) {
            row[u] = kBlack;
            break;
          }
        }
      }
    }
  }
  // For every output (distorted) pixel, the ideal pinhole pixel it sees; a row at a time
  // (the points of a whole large image would be 32 bytes a pixel).
  cv::Mat k;
  cv::eigen2cv(Eigen::Matrix3d(camera.CameraMatrix()), k);
  ideal_x_.create(camera.height(), camera.width(), CV_32F);
  ideal_y_.create(camera.height(), camera.width(), CV_32F);
  std::vector<cv::Point2d> pixels(camera.width()), ideal;
  for (int y = 0; y < camera.height(); ++y) {
    for (int x = 0; x < camera.width(); ++x) pixels[x] = cv::Point2d(x, y);
    cv::undistortPoints(pixels, ideal, k, camera.Distortion(), cv::noArray(), k,
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 40, 1e-10));
    for (int x = 0; x < camera.width(); ++x) {
      // A pixel the model cannot undistort sees the background.
      const bool finite = std::isfinite(ideal[x].x) && std::isfinite(ideal[x].y);
      ideal_x_.at<float>(y, x) = finite ? static_cast<float>(ideal[x].x) : -1e6f;
      ideal_y_.at<float>(y, x) = finite ? static_cast<float>(ideal[x].y) : -1e6f;
    }
  }
}

std::vector<Eigen::Vector2d> TargetRenderer::TruePoints(const Rigid3& T_camera_target) const {
  std::vector<Eigen::Vector2d> out;
  for (const auto& p : pattern_.Points()) out.push_back(camera_.Project(T_camera_target * p));
  return out;
}

cv::Mat TargetRenderer::Render(const Rigid3& T_camera_target, double blur_sigma_px,
                               double noise_sigma, uint64_t seed) const {
  const double s = pattern_.spacing;
  const double offset = kMarginSpacings * s + s;
  // Homography texture pixel -> ideal image pixel: K [r1 r2 t] A.
  Eigen::Matrix3d a;
  a << 1 / pixels_per_unit_, 0, 0.5 / pixels_per_unit_ - offset, 0, 1 / pixels_per_unit_,
      0.5 / pixels_per_unit_ - offset, 0, 0, 1;
  Eigen::Matrix3d rt;
  const Eigen::Matrix3d r = T_camera_target.RotationMatrix();
  rt.col(0) = r.col(0);
  rt.col(1) = r.col(1);
  rt.col(2) = T_camera_target.translation();
  const Eigen::Matrix3d h = camera_.CameraMatrix() * rt * a;
  cv::Mat hcv;
  cv::eigen2cv(h, hcv);
  // Render the ideal image a little larger than the output, since distortion pulls in
  // content from outside the frame.
  const int pad = camera_.width() / 4;
  cv::Mat shift = (cv::Mat_<double>(3, 3) << 1, 0, pad, 0, 1, pad, 0, 0, 1);
  cv::Mat ideal;
  cv::warpPerspective(texture_, ideal, shift * hcv,
                      cv::Size(camera_.width() + 2 * pad, camera_.height() + 2 * pad), cv::INTER_AREA,
                      cv::BORDER_CONSTANT, cv::Scalar(kBackground));
  cv::Mat mx = ideal_x_ + pad, my = ideal_y_ + pad;
  cv::Mat image;
  cv::remap(ideal, image, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(kBackground));
  cv::Mat f;
  image.convertTo(f, CV_32F);
  if (blur_sigma_px > 0) cv::GaussianBlur(f, f, cv::Size(0, 0), blur_sigma_px);
  if (noise_sigma > 0) {
    cv::RNG rng(seed);
    cv::Mat noise(f.size(), CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, noise_sigma);
    f += noise;
  }
  f.convertTo(image, CV_8U);  // saturating
  return image;
}

void WriteSyntheticCameraSet(const std::string& folder, const Camera& camera,
                             const Pattern& pattern, const SynthSetOptions& options) {
  OutputSet outputs;
  outputs.AddFolder(folder);
  WriteSyntheticCameraSet(&outputs, folder, camera, pattern, options);
  outputs.Commit();
}

void WriteSyntheticCameraSet(OutputSet* outputs, const std::string& folder, const Camera& camera,
                             const Pattern& pattern, const SynthSetOptions& options) {
  Require(options.num_views >= 1, "number of views must be at least 1");
  const auto poses = RandomTargetPoses(camera, pattern, options.num_views, options.seed, options.poses);
  const TargetRenderer renderer(camera, pattern);
  nlohmann::json views = nlohmann::json::array();
  for (size_t i = 0; i < poses.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "img_%03zu.png", i);
    const cv::Mat image =
        renderer.Render(poses[i], options.blur_sigma_px, options.noise_sigma, options.seed * 1000 + i);
    std::vector<uchar> png;
    EncodeImage(".png", image, &png);
    outputs->Write(folder + "/" + name, std::string(png.begin(), png.end()));
    nlohmann::json m = nlohmann::json::array();
    const Eigen::Matrix4d t = poses[i].Matrix();
    for (int r = 0; r < 4; ++r) m.push_back({t(r, 0), t(r, 1), t(r, 2), t(r, 3)});
    nlohmann::json pts = nlohmann::json::array();
    for (const auto& p : renderer.TruePoints(poses[i])) {
      // Poses are kept only with their points inside the image, so this holds; were it
      // not to, ground_truth.json would hold null (nlohmann's NaN).
      Require(p.allFinite() && t.allFinite(), "the camera does not project view " + std::to_string(i) +
                                                  " of the target to finite pixels: check its intrinsics");
      pts.push_back({p.x(), p.y()});
    }
    views.push_back({{"file", name}, {"T_camera_target", m}, {"points", pts}});
  }
  const auto& p = camera.params();
  nlohmann::json truth = {
      {"image_width", camera.width()},
      {"image_height", camera.height()},
      {"distortion_model", DistortionModelName(camera.model())},
      {"intrinsics", {{"fx", p[0]}, {"fy", p[1]}, {"cx", p[2]}, {"cy", p[3]}}},
      {"distortion_coefficients", camera.Distortion()},
      {"pattern", pattern.ToString()},
      {"unit", pattern.unit},
      {"blur_sigma_px", options.blur_sigma_px},
      {"noise_sigma", options.noise_sigma},
      {"seed", options.seed},
      {"views", views}};
  outputs->Write(folder + "/ground_truth.json", FiniteJsonText(truth));
}

}  // namespace flexvi
