// What `flexvi capture` writes (docs/capture.md): the frames as PNG files and a sidecar
// JSON (capture.json) with the cameras, their settings as read back, and every frame's id
// and timestamps; for a stereo capture also a pairs list that `calibrate stereo --pairs`
// reads, each pair's time difference and the pairs dropped with their reasons. Everything
// is staged in an OutputSet: written together at Commit(), or not at all.
#pragma once

#include <string>
#include <vector>

#include "flexvi/capture/camera_capture.h"
#include "flexvi/core/output_set.h"

namespace flexvi {

// The cameras as JSON text: [{"id", "vendor", "model", "serial", "address", "protocol"}].
std::string CameraListJson(const std::vector<CameraInfo>& cameras);

// Stages folder/frame_000.png ... (numbered by trigger) and folder/capture.json; `folder`
// is, or is inside, a folder declared in `outputs`. Returns the image paths.
std::vector<std::string> StageCapture(OutputSet* outputs, const std::string& folder, const CaptureResult& capture);

// Stages folder/left_000.png, folder/right_000.png (numbered by trigger: dropped pairs leave
// gaps, and left and right files of one pair share their number), folder/pairs.txt (one
// "left,right" line a pair, absolute paths) and folder/capture.json (with max_pair_dt_ms,
// per-pair dt and the dropped pairs). Returns the pairs' paths.
std::vector<std::pair<std::string, std::string>> StageStereoCapture(OutputSet* outputs, const std::string& folder,
                                                                    const StereoCaptureResult& capture,
                                                                    double max_pair_dt_ms);

}  // namespace flexvi
