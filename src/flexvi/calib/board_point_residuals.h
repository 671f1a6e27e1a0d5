// Residuals gathered by board point: where on the board the model does not fit.
//
// Corner rejection treats every large residual as an outlier of its own view. When the lens
// model or the board's shape is wrong at one place of the board (its corners, say), the same
// board points come out large in view after view, are rejected again and again, and the
// evidence of the model error is deleted (issue 26: on real captures board points 8 and 54
// were rejected in 120 and 106 of 288 views, their mean residual 8-14 standard errors from
// zero). Per board point over all views (rejected corners included): its mean residual,
// in the image and on the board, its standard error, its RMS and how often it was rejected,
// and warnings when rejections concentrate on a few points or a point's mean is far from
// zero.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "flexvi/calib/corner_residuals.h"
#include "flexvi/calib/mono_calibration.h"

namespace flexvi {

struct BoardPointResidual {
  Eigen::Vector2d board_xy = Eigen::Vector2d::Zero();  // the point on the board (target unit)
  int index = 0;            // the board point's index (the pattern's point order)
  int views = 0;            // views that saw it
  int rejected = 0;         // of those, views whose corner rejection dropped it
  double rms_px = 0;        // over all its observations, rejected ones included
  // Mean residual (predicted - observed) in the image (pixels), its standard error per
  // axis, and the same displacement on the board plane (target unit, through each view's
  // local projection), where a bias of the board's shape shows the same way in every view.
  Eigen::Vector2d mean_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d mean_se_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d mean_board = Eigen::Vector2d::Zero();
  double mean_sigmas = 0;   // |mean| in standard errors (the larger axis); 0 when views < 2
};

struct BoardPointResidualOptions {
  // Rejections "concentrate" when the fewest board points holding 3/4 of all rejections
  // are at most this fraction of the points seen, each rejected in at least
  // `min_rejected_fraction` of its views, and there are at least `min_rejections`.
  double concentrated_points_fraction = 0.1;
  double min_rejected_fraction = 0.2;
  int min_rejections = 10;
  // A point's mean residual is a warning beyond this many standard errors and this size.
  double biased_sigmas = 5.0;
  double biased_min_px = 0.05;
  int min_views = 5;  // points seen in fewer views are not judged
  void Check() const;
};

struct BoardPointResiduals {
  std::vector<BoardPointResidual> points;  // by index
  double median_rms_px = 0;                // of the points' RMS
  std::vector<std::string> warnings;       // what a user must know, in words
};

// Groups the residuals (CameraCornerResiduals) by board point. The points are identified by
// their board coordinates, so patterns with ids (ChArUco) and partial views work alike;
// `index` is the first index a view gave the point.
BoardPointResiduals SummariseBoardPoints(const MonoCalibrationResult& result,
                                         const std::vector<ViewObservations>& views,
                                         const CornerResiduals& residuals,
                                         const BoardPointResidualOptions& options = {});

}  // namespace flexvi
