// flexvi compare camera|stereo: how two calibrations differ in projection.
#include <iostream>
#include <memory>

#include "common.h"
#include "flexvi/calib/compare_calibrations.h"
#include "flexvi/core/error.h"
#include "flexvi/core/finite_check.h"
#include "flexvi/core/output_set.h"
#include "flexvi/core/files.h"
#include "flexvi/io/camera_yaml.h"
#include "flexvi/io/opencv_storage.h"
#include "flexvi/io/stereo_yaml.h"
#include "flexvi/report/report.h"

namespace flexvi::app {

namespace {

struct CompareArgs {
  std::string a, b, report;
  bool json = false;
  CameraCompareOptions options;
};

void PrintDifference(const char* name, const ProjectionDifference& d) {
  std::printf("%sprojection difference: mean %.4f px, median %.4f, max %.4f over %d pixels, after fitting a "
              "rotation of %.5f deg (without it: mean %.4f, max %.4f px)\n",
              name, d.mean_px, d.median_px, d.max_px, d.pixels_compared, d.rotation_deg, d.mean_px_uncompensated,
              d.max_px_uncompensated);
}

// What a camera file holds of its uncertainty: "covariance" (the intrinsics' covariance),
// "std devs" (each parameter's alone: flexvi's files, OpenCV's sample's) or "none".
std::string UncertaintyIn(const std::string& path) {
  const cv::FileStorage fs = OpenStorage(ReadFile(path, kCalibrationFile), path);
  if (!fs["intrinsics_covariance"].empty()) return "covariance";
  if (!fs["std_dev"].empty() || !fs["intrinsics_std_dev"].empty()) return "std devs";
  return "none";
}

// The difference in units of the predicted difference needs, from both files, the
// intrinsics' covariance (std devs alone drop the correlations of fx with k1, cx with p1,
// which set the projection's uncertainty) and the region each observed. No file holds
// both today: the reason instead of a number.
std::string ScaleAbsentReason(const CompareArgs& a) {
  const std::string ua = UncertaintyIn(a.a), ub = UncertaintyIn(a.b);
  if (ua == "none" || ub == "none")
    return std::string(ua == "none" ? "A" : "B") + " carries no uncertainty: the difference has no scale";
  if (ua == "covariance" && ub == "covariance")
    return "the files carry the intrinsics' covariance but not the region each calibration observed, which the "
           "predicted difference needs; `flexvi validate camera` on the images gives the scale (docs/validation.md)";
  return "the files carry the intrinsics' std devs, but neither their covariance nor the region each calibration "
         "observed, which the predicted difference needs; `flexvi validate camera` on the images gives the scale "
         "(docs/validation.md)";
}

void RunCamera(const CompareArgs& a) {
  OutputSet outputs;
  if (!a.report.empty()) outputs.AddFile(a.report);
  const Camera ca = ReadOpenCVCamera(a.a), cb = ReadOpenCVCamera(a.b);
  const ProjectionDifference d = CompareCameras(ca, cb, a.options);
  const std::string no_scale = ScaleAbsentReason(a);
  nlohmann::json j = CameraDifferenceJson(d, ca, a.a, a.b);
  j["scale"] = nullptr;  // the difference in units of the predicted difference: absent
  j["scale_absent_reason"] = no_scale;
  if (!a.report.empty()) outputs.Write(a.report, ReportHtml(j, ReportOptions()));
  outputs.Commit();
  if (a.json) {
    std::cout << FiniteJsonText(j) << "\n";
    return;
  }
  PrintDifference("", d);
  std::printf("scale: none: %s\n", no_scale.c_str());
}

void RunStereo(const CompareArgs& a) {
  OutputSet outputs;
  if (!a.report.empty()) outputs.AddFile(a.report);
  std::string unit_a, unit_b;
  const StereoRig ra = ReadStereoRig(a.a, &unit_a), rb = ReadStereoRig(a.b, &unit_b);
  Require(unit_a == unit_b, "the rigs are in different units (" + unit_a + " and " + unit_b + ")");
  const StereoDifference d = CompareStereoRigs(ra, rb, a.options);
  const nlohmann::json j = StereoDifferenceJson(d, ra, a.a, a.b, unit_a);
  if (!a.report.empty()) outputs.Write(a.report, ReportHtml(j, ReportOptions()));
  outputs.Commit();
  if (a.json) {
    std::cout << FiniteJsonText(j) << "\n";
    return;
  }
  std::printf("baseline %.4f -> %.4f %s (%+.4f); rotation between the rigs %.5f deg; T directions %.5f deg apart\n",
              d.baseline_a, d.baseline_b, unit_a.c_str(), d.baseline_b - d.baseline_a, d.rotation_deg,
              d.translation_direction_deg);
  PrintDifference("left:  ", d.left);
  PrintDifference("right: ", d.right);
  std::printf("rectification: rectified pixels move by %.4f px on average (max %.4f), vertically %.4f (max %.4f)\n",
              d.rectified_mean_px, d.rectified_max_px, d.rectified_mean_abs_dy_px, d.rectified_max_abs_dy_px);
}

void AddCommon(CLI::App* cmd, CompareArgs* args, const char* what) {
  cmd->add_option("A", args->a, std::string("first ") + what)->required();
  cmd->add_option("B", args->b, std::string("second ") + what)->required();
  cmd->add_flag("--json", args->json, "print the result as one JSON object on stdout");
  cmd->add_option("--report", args->report, "also write an HTML report (one self-contained file)");
  cmd->add_option("--grid", args->options.grid_columns, "pixels compared across the image")
      ->check(CLI::Range(4, 1000))->capture_default_str();
  cmd->add_option("--fit-radius", args->options.fit_radius_px,
                  "fit the rotation on pixels within this radius of the centre (px; 0: the whole image)")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  cmd->add_flag("--no-rotation-fit", [args](int64_t) { args->options.fit_rotation = false; },
                "compare the frames as they are (no rotation fitted)");
}

}  // namespace

void AddCompare(CLI::App* compare) {
  auto ca = std::make_shared<CompareArgs>();
  auto* cam = compare->add_subcommand("camera", "projection difference of two camera calibrations (OpenCV YAML)");
  AddCommon(cam, ca.get(), "camera file (OpenCV YAML)");
  cam->callback([ca]() { RunCamera(*ca); });
  auto sa = std::make_shared<CompareArgs>();
  auto* st = compare->add_subcommand("stereo", "baseline, rotation, projection and rectification differences of two rigs");
  AddCommon(st, sa.get(), "stereo file (OpenCV YAML)");
  st->callback([sa]() { RunStereo(*sa); });
}

}  // namespace flexvi::app
