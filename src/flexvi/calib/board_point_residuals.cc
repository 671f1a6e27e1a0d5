#include "flexvi/calib/board_point_residuals.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <utility>

#include <Eigen/LU>

#include "flexvi/core/error.h"

namespace flexvi {

namespace {

std::string Fixed(double x, int digits) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", digits, x);
  return text;
}

// "8", "8 and 54", "0, 8 and 54"
std::string ListInWords(const std::vector<std::string>& items) {
  std::string out;
  for (size_t i = 0; i < items.size(); ++i)
    out += (i == 0 ? "" : (i + 1 == items.size() ? " and " : ", ")) + items[i];
  return out;
}

struct Accumulator {
  Eigen::Vector2d board_xy;
  int views = 0, rejected = 0;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero(), sum_sq = Eigen::Vector2d::Zero();
  Eigen::Vector2d sum_board = Eigen::Vector2d::Zero();
  double sum_norm_sq = 0;
};

}  // namespace

void BoardPointResidualOptions::Check() const {
  Require(concentrated_points_fraction > 0 && concentrated_points_fraction <= 1,
          "concentrated_points_fraction must be in (0, 1]");
  Require(min_rejected_fraction >= 0 && min_rejected_fraction <= 1, "min_rejected_fraction must be in [0, 1]");
  Require(min_rejections >= 1, "min_rejections must be at least 1");
  Require(std::isfinite(biased_sigmas) && biased_sigmas > 0, "biased_sigmas must be positive");
  Require(std::isfinite(biased_min_px) && biased_min_px >= 0, "biased_min_px must be 0 or more");
  Require(min_views >= 2, "min_views must be at least 2");
}

BoardPointResiduals SummariseBoardPoints(const MonoCalibrationResult& r, const std::vector<ViewObservations>& views,
                                         const CornerResiduals& corner_residuals, const BoardPointResidualOptions& o) {
  o.Check();
  const auto& residuals = corner_residuals.residuals;
  Require(residuals.size() == views.size() && r.views.size() == views.size(),
          "internal: the residuals do not match the views");
  std::vector<std::vector<char>> rejected(views.size());
  for (size_t v = 0; v < views.size(); ++v) rejected[v].assign(views[v].object_points.size(), 0);
  for (const auto& p : r.rejected_points) rejected.at(p.view).at(p.point) = 1;
  double scale = 1;
  for (const auto& v : views)
    for (const auto& p : v.object_points) scale = std::max(scale, p.head<2>().cwiseAbs().maxCoeff());
  const double h = 1e-4 * scale;  // step of the local projection's derivative (target unit)

  // Board points by their coordinates, in row-major order (y, then x).
  const auto key = [scale](const Eigen::Vector3d& p) {
    return std::make_pair(std::llround(p.y() / scale * 1e7), std::llround(p.x() / scale * 1e7));
  };
  std::map<std::pair<long long, long long>, Accumulator> points;
  for (size_t v = 0; v < views.size(); ++v) {
    Require(residuals[v].size() == views[v].object_points.size(), "internal: the residuals do not match the views");
    const Rigid3& T = r.views[v].T_camera_target;
    for (size_t k = 0; k < views[v].object_points.size(); ++k) {
      const Eigen::Vector3d& X = views[v].object_points[k];
      const Eigen::Vector2d& e = residuals[v][k];
      if (!e.allFinite()) continue;
      Accumulator& a = points[key(X)];
      a.board_xy = X.head<2>();
      ++a.views;
      a.rejected += rejected[v][k];
      a.sum += e;
      a.sum_sq += e.cwiseProduct(e);
      a.sum_norm_sq += e.squaredNorm();
      // The residual carried onto the board plane through the view's local projection.
      Eigen::Matrix2d J;
      for (int axis = 0; axis < 2; ++axis) {
        Eigen::Vector3d step = Eigen::Vector3d::Zero();
        step[axis] = h;
        J.col(axis) = (r.camera.Project(T * (X + step)) - r.camera.Project(T * (X - step))) / (2 * h);
      }
      if (std::abs(J.determinant()) > 1e-12 && J.allFinite()) a.sum_board += J.inverse() * e;
    }
  }

  BoardPointResiduals out;
  int index = 0;
  std::vector<double> rms;
  for (const auto& [k, a] : points) {
    BoardPointResidual p;
    p.board_xy = a.board_xy;
    p.index = index++;
    p.views = a.views;
    p.rejected = a.rejected;
    p.rms_px = std::sqrt(a.sum_norm_sq / a.views);
    p.mean_px = a.sum / a.views;
    p.mean_board = a.sum_board / a.views;
    if (a.views >= 2) {
      const Eigen::Vector2d var =
          ((a.sum_sq - a.views * p.mean_px.cwiseProduct(p.mean_px)) / (a.views - 1)).cwiseMax(0.0);
      p.mean_se_px = (var / a.views).cwiseSqrt();
      for (int axis = 0; axis < 2; ++axis)
        if (p.mean_se_px[axis] > 0) p.mean_sigmas = std::max(p.mean_sigmas, std::abs(p.mean_px[axis]) / p.mean_se_px[axis]);
    }
    rms.push_back(p.rms_px);
    out.points.push_back(p);
  }
  if (out.points.empty()) return out;
  std::sort(rms.begin(), rms.end());
  out.median_rms_px = rms[rms.size() / 2];

  // Rejections on a few points.
  int total_rejected = 0;
  for (const auto& p : out.points) total_rejected += p.rejected;
  if (total_rejected >= o.min_rejections) {
    std::vector<const BoardPointResidual*> by_rejections;
    for (const auto& p : out.points) by_rejections.push_back(&p);
    std::stable_sort(by_rejections.begin(), by_rejections.end(),
                     [](const auto* a, const auto* b) { return a->rejected > b->rejected; });
    std::vector<const BoardPointResidual*> few;
    int held = 0;
    for (const auto* p : by_rejections) {
      if (4 * held >= 3 * total_rejected) break;
      few.push_back(p);
      held += p->rejected;
    }
    const bool concentrated =
        few.size() <= std::max<size_t>(1, static_cast<size_t>(o.concentrated_points_fraction * out.points.size())) &&
        std::all_of(few.begin(), few.end(), [&](const auto* p) {
          return p->views >= o.min_views && p->rejected >= o.min_rejected_fraction * p->views;
        });
    if (concentrated) {
      std::vector<std::string> ids, shares, spreads;
      for (const auto* p : few) {
        ids.push_back(std::to_string(p->index));
        shares.push_back(Fixed(100.0 * p->rejected / p->views, 0) + "%");
        spreads.push_back(Fixed(p->rms_px, 2));
      }
      out.warnings.push_back(
          std::string(few.size() == 1 ? "board point " : "board points ") + ListInWords(ids) + " rejected in " +
          ListInWords(shares) + " of the views that saw " + (few.size() == 1 ? "it" : "them") + " (" +
          std::to_string(held) + " of " + std::to_string(total_rejected) + " rejected corners; RMS " +
          ListInWords(spreads) + " px against " + Fixed(out.median_rms_px, 2) +
          " px for the median point): a model problem (the lens model or the board's shape), not outliers");
    }
  }

  // Points whose mean residual is far from zero.
  std::vector<const BoardPointResidual*> biased;
  for (const auto& p : out.points)
    if (p.views >= o.min_views && p.mean_sigmas >= o.biased_sigmas && p.mean_px.norm() >= o.biased_min_px)
      biased.push_back(&p);
  if (!biased.empty()) {
    std::stable_sort(biased.begin(), biased.end(),
                     [](const auto* a, const auto* b) { return a->mean_sigmas > b->mean_sigmas; });
    const size_t shown = std::min<size_t>(biased.size(), 6);
    std::vector<std::string> ids, sizes;
    for (size_t i = 0; i < shown; ++i) {
      ids.push_back(std::to_string(biased[i]->index));
      sizes.push_back(Fixed(biased[i]->mean_px.norm(), 2));
    }
    out.warnings.push_back(
        std::to_string(biased.size()) + " of " + std::to_string(out.points.size()) + " board points have a mean " +
        "residual beyond " + Fixed(o.biased_sigmas, 0) + " standard errors (" +
        (biased.size() > shown ? "the worst: " : "") + "points " + ListInWords(ids) + ": " + ListInWords(sizes) +
        " px, up to " + Fixed(biased[0]->mean_sigmas, 0) +
        " standard errors): the model does not fit there, whatever the std devs say");
  }
  return out;
}

}  // namespace flexvi
