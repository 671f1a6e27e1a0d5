#include "flexvi/ops/calibrate_camera.h"

#include <utility>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/io/calibration_json.h"
#include "flexvi/ops/calibrate_camera_json.h"
#include "flexvi/pipeline/image_sets.h"
#include "flexvi/report/report.h"
#include "flexvi/target/pattern.h"

namespace flexvi::ops {

void CalibrateCameraRequest::Check() const {
  CheckOptions(*this);
  SolverOptions();
  MapOptions();
}

MonoCalibrationOptions CalibrateCameraRequest::SolverOptions() const {
  CameraCalibrationChoices c = choices;
  c.threads = detection.threads;
  return c.ToOptions();
}

ProjectionUncertaintyOptions CalibrateCameraRequest::MapOptions() const {
  ProjectionUncertaintyOptions maps;
  maps.distances = uncertainty_distances;
  maps.Check();
  return maps;
}

namespace {

// The solve and what comes with it, from the views the run holds.
CalibrateCameraResult Finish(const CalibrateCameraRequest& request, const MonoCalibrationOptions& solver,
                             CameraCalibrationRun run) {
  CalibrateCameraResult out;
  out.run = std::move(run);
  out.residuals = CameraCornerResiduals(out.run.result, out.run.views);
  out.uncertainty = CameraProjectionUncertainty(out.run.result, out.run.views, solver, request.MapOptions());
  out.warnings = CameraRunWarnings(out.run);
  return out;
}

MonoCalibrationOptions WithProgress(MonoCalibrationOptions o, const ProgressFn& progress,
                                    const std::function<bool()>& cancelled) {
  if (progress) o.std_dev_options.progress = [progress](size_t done, size_t total) { progress("bootstrap", done, total); };
  if (cancelled) o.interrupted = cancelled;
  return o;
}

}  // namespace

CalibrateCameraResult Run(const CalibrateCameraRequest& request, const ProgressFn& progress,
                          const std::function<bool()>& cancelled) {
  request.Check();
  const Pattern pattern = Pattern::Parse(request.pattern);
  return RunOnFiles(request, pattern, ExpandImageSet(request.images), progress, cancelled);
}

CalibrateCameraResult RunOnFiles(const CalibrateCameraRequest& request, const Pattern& pattern,
                                 const std::vector<std::string>& files, const ProgressFn& progress,
                                 const std::function<bool()>& cancelled) {
  const MonoCalibrationOptions solver = request.SolverOptions();
  request.MapOptions();
  const auto detections = DetectImages(files, pattern, request.detection.ToDetectorOptions(), progress);
  if (progress) progress("calibrating", 0, 1);
  CalibrateCameraResult out = Finish(
      request, solver, CalibrateCameraFromDetections(pattern, detections, WithProgress(solver, progress, cancelled)));
  out.images = detections.size();
  for (const auto& d : detections) out.images_found += d.found ? 1 : 0;
  return out;
}

CalibrateCameraResult RunFromViews(const CalibrateCameraRequest& request, const Pattern& pattern,
                                   std::vector<ViewObservations> views, int width, int height,
                                   const ProgressFn& progress) {
  const MonoCalibrationOptions solver = request.SolverOptions();
  request.MapOptions();
  CalibrateCameraResult out = Finish(
      request, solver,
      CalibrateCameraFromViews(pattern, std::move(views), width, height, WithProgress(solver, progress, nullptr)));
  out.images = out.images_found = out.run.views.size();
  return out;
}

nlohmann::json ToJson(const CalibrateCameraResult& r) {
  nlohmann::json j = CameraCalibrationJson(r.run);
  AddCameraReportData(r.run.result, r.run.views, r.residuals, r.uncertainty, &j);
  return j;
}

}  // namespace flexvi::ops
