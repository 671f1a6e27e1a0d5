// Checks of an image set that a calibration's own numbers do not reveal: how much of the
// image the target's corners cover (distortion is extrapolated where there are none), and
// whether one set holds images of two cameras.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "flexvi/calib/mono_calibration.h"

namespace flexvi {

struct CoverageOptions {
  int grid = 10;                   // the image is divided into grid x grid cells
  double border_fraction = 0.08;   // warn when a strip this wide (of the width or height)
                                   // along an image border holds no corner
  double corner_fraction = 0.15;   // warn when a corner region this wide and high holds none
  void Check() const;
};

struct ImageCoverage {
  double cells_covered = 0;        // fraction of the grid's cells holding at least one corner
  // The corners' extent over all views (pixels); the uncovered strip along each border is
  // min_x, width - 1 - max_x, min_y, height - 1 - max_y.
  double min_x = 0, max_x = 0, min_y = 0, max_y = 0;
  std::array<bool, 4> corner_covered{};  // top-left, top-right, bottom-left, bottom-right
  std::vector<std::string> warnings;     // one sentence each, with the numbers
};

// Corner coverage of the image over all views. Throws flexvi::Error on no points.
ImageCoverage MeasureCoverage(const std::vector<ViewObservations>& views, int width, int height,
                              const CoverageOptions& options = {});

struct MixedCamerasOptions {
  int min_views_per_group = 5;     // groups smaller than this are not compared
  double rms_ratio = 1.3;          // warn when the pooled RMS exceeds the groups' by this
  double param_sigmas = 5.0;       // or fx, fy, cx, cy of two groups differ by this many of
                                   // their combined standard deviations
  void Check() const;
};

struct MixedCamerasCheck {
  bool checked = false;            // the file names form at least two groups large enough
  std::vector<std::string> groups; // file-name stems ("cam1_", "cam2_"), with their sizes
  double pooled_rms_px = 0, groups_rms_px = 0;  // all views in one model vs one per group
  int shared_numbers = 0;          // frame numbers that appear under two stems (cam1_014, cam2_014)
  bool looks_mixed = false;
  std::string warning;             // the evidence, when looks_mixed
};

// Views whose file names differ by more than their numbers (cam1_014 vs cam2_014) are
// grouped by the name with its digits at the end removed; when at least two groups have
// enough views, each group is calibrated alone (with `options_used`, the calibration's
// model) and compared with `pooled`. The set looks mixed when images of the groups fit one
// model markedly worse than one model each, or give distinct intrinsics, or when the same
// frame numbers appear under two names (a stereo rig's pairs): two similar cameras fit one
// model nearly as well as two (a principal point offset trades against the board poses),
// so the data alone cannot always tell.
MixedCamerasCheck CheckMixedCameras(const std::vector<ViewObservations>& views, int width, int height,
                                    const MonoCalibrationResult& pooled, const MonoCalibrationOptions& options_used,
                                    const MixedCamerasOptions& options = {});

}  // namespace flexvi
