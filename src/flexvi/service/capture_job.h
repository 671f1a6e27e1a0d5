// The service's `capture` operation (docs/service.md, docs/capture.md): capture N views
// from a camera (capture/camera_capture.h) into a folder inside the image roots, then
// calibrate them, as one job. The frames are written through an OutputSet (all or none)
// with their capture.json; the calibration is the `calibrate` kind `camera` job on them,
// so the registry version holds the frames' content hashes, and its options the capture's.
#pragma once

#include <nlohmann/json.hpp>

#include "flexvi/service/calibration_job.h"

namespace flexvi {

// A stereo capture names its two cameras in "stereo" ([left, right]) instead of "camera":
// both triggered together, frames paired by timestamp (capture setting max_pair_dt_ms),
// written with a pairs list, then a kind stereo calibration on it.
//
// Throws flexvi::Error with one line for a capture request the service cannot run:
// device, camera (or stereo), count (1..1000), pattern, out (absolute, inside the image roots, its
// parent an existing folder), "capture" settings (exposure_us, gain_db, interval_s,
// timeout_ms, pixel_format) of the wrong type or range, and the calibrate options
// (as for kind camera).
void CheckCaptureRequest(const nlohmann::json& request, const ImageRoots& roots);

// The calibrate request a capture request ends in: kind camera on out/frame_*.png, or
// kind stereo on the pairs list out/pairs.txt.
nlohmann::json CalibrateRequestOfCapture(const nlohmann::json& request);

// Captures, writes the frames, calibrates. Progress stages "capturing", then those of
// the calibration; a cancel stops between frames.
CalibrationRecord RunCaptureJob(const nlohmann::json& request, const ImageRoots& roots, const JobContext& context);

}  // namespace flexvi
