// flexvi detect: target points in every image, as JSON (ops/detect.h); optionally drawn
// on the images.
#include "flexvi/ops/detect.h"

#include <filesystem>
#include <iostream>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>  // the IMREAD_/IMWRITE_ flags only (image/image_codec.h decodes and encodes)
#include <opencv2/imgproc.hpp>

#include "common.h"
#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/output_set.h"
#include "flexvi/image/image_codec.h"
#include "option_binding.h"

namespace flexvi::app {

namespace {

struct DetectArgs {
  ops::DetectRequest request;
  std::string output;
  std::string draw_dir;
};

void Run(const DetectArgs& a) {
  OutputSet outputs;  // the JSON and the drawn images appear together, at the end
  const bool to_stdout = a.output.empty() || a.output == "-";
  if (!to_stdout) outputs.AddFile(a.output);
  if (!a.draw_dir.empty()) outputs.AddFolder(a.draw_dir);
  const ops::DetectResult r = ops::Run(a.request, DetectionProgress);
  const Pattern& pattern = r.pattern;
  const auto& detections = r.detections;
  const std::string json = ops::ToJsonText(r);
  if (!to_stdout) outputs.Write(a.output, json);
  for (const auto& d : detections) {
    if (!d.found) Info(d.file + ": " + d.reason);
    if (a.draw_dir.empty()) continue;
    cv::Mat image = ReadImage(d.file, cv::IMREAD_COLOR);
    if (d.found) {
      std::vector<cv::Point2f> pts;
      for (const auto& p : d.points) pts.emplace_back(p.x(), p.y());
      if (pattern.HasIds()) {  // each corner with its id
        for (size_t k = 0; k < pts.size(); ++k) {
          cv::circle(image, pts[k], 5, cv::Scalar(0, 200, 0), 2);
          cv::putText(image, std::to_string(d.Id(k)), pts[k] + cv::Point2f(6, -6),
                      cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 255), 1);
        }
      } else {
        cv::drawChessboardCorners(image, cv::Size(pattern.columns, pattern.rows), pts,
                                  true);
        // Mark point 0 so that the canonical numbering can be checked by eye.
        cv::circle(image, pts[0], 12, cv::Scalar(0, 0, 255), 3);
      }
    }
    std::vector<uchar> png;
    EncodeImage(".png", image, &png);
    outputs.Write(
        a.draw_dir + "/" + std::filesystem::path(d.file).stem().string() + ".png",
        std::string(png.begin(), png.end()));
  }
  outputs.Commit();
  if (to_stdout) std::cout << json << "\n";
  Info("target found in " + std::to_string(r.found) + " of " +
       std::to_string(detections.size()) + " images");
}

}  // namespace

void AddDetect(CLI::App* app) {
  auto args = std::make_shared<DetectArgs>();
  auto* cmd = app->add_subcommand("detect", "find the target's points in images (JSON)");
  BindOptions(cmd, &args->request);
  cmd->add_option("-o,--output", args->output, "JSON file to write (default: stdout)");
  cmd->add_option("--draw", args->draw_dir,
                  "folder for images with the detections drawn (point 0 circled)");
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
