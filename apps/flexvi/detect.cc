// flexvi detect: target points in every image, as JSON; optionally drawn on the images.
#include <filesystem>
#include <iostream>
#include <memory>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common.h"
#include "flexvi/core/error.h"
#include "flexvi/core/files.h"

namespace flexvi::app {

namespace {

struct DetectArgs {
  DetectionArgs detection;
  std::string output;
  std::string draw_dir;
};

void Run(const DetectArgs& a) {
  const Pattern pattern = Pattern::Parse(a.detection.pattern);
  if (!a.draw_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(a.draw_dir, ec);
    Require(!ec, "cannot create folder '" + a.draw_dir + "'");
  }
  const auto detections = DetectAll(a.detection, pattern);
  const std::string json = DetectionsToJson(pattern, detections);
  if (a.output.empty() || a.output == "-") {
    std::cout << json << "\n";
  } else {
    WriteFileAtomically(a.output, json);
  }
  size_t found = 0;
  for (const auto& d : detections) {
    found += d.found;
    if (!d.found) Info(d.file + ": " + d.reason);
    if (a.draw_dir.empty()) continue;
    cv::Mat image = cv::imread(d.file, cv::IMREAD_COLOR);
    if (d.found) {
      std::vector<cv::Point2f> pts;
      for (const auto& p : d.points) pts.emplace_back(p.x(), p.y());
      cv::drawChessboardCorners(image, cv::Size(pattern.columns, pattern.rows), pts, true);
      // Mark point 0 so that the canonical numbering can be checked by eye.
      cv::circle(image, pts[0], 12, cv::Scalar(0, 0, 255), 3);
    }
    std::vector<uchar> png;
    cv::imencode(".png", image, png);
    WriteFileAtomically(a.draw_dir + "/" + std::filesystem::path(d.file).stem().string() + ".png",
                        std::string(png.begin(), png.end()));
  }
  Info("target found in " + std::to_string(found) + " of " + std::to_string(detections.size()) + " images");
}

}  // namespace

void AddDetect(CLI::App* app) {
  auto args = std::make_shared<DetectArgs>();
  auto* cmd = app->add_subcommand("detect", "find the target's points in images (JSON)");
  args->detection.Add(cmd);
  cmd->add_option("-o,--output", args->output, "JSON file to write (default: stdout)");
  cmd->add_option("--draw", args->draw_dir, "folder for images with the detections drawn (point 0 circled)");
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
