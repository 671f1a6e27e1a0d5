#include "flexvi/calib/image_set_checks.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

#include "flexvi/core/error.h"

namespace flexvi {

void CoverageOptions::Check() const {
  Require(grid >= 2 && border_fraction > 0 && border_fraction < 0.5 && corner_fraction > 0 && corner_fraction < 0.5,
          "coverage options: grid >= 2, fractions in (0, 0.5)");
}

void MixedCamerasOptions::Check() const {
  Require(min_views_per_group >= 3 && rms_ratio > 1 && param_sigmas > 0, "mixed-camera check options out of range");
}

ImageCoverage MeasureCoverage(const std::vector<ViewObservations>& views, int width, int height,
                              const CoverageOptions& o) {
  o.Check();
  ImageCoverage c;
  std::vector<char> cells(o.grid * o.grid, 0);
  c.min_x = c.min_y = 1e300;
  c.max_x = c.max_y = -1e300;
  const double cw = o.corner_fraction * width, ch = o.corner_fraction * height;
  int points = 0;
  for (const auto& v : views)
    for (const auto& p : v.image_points) {
      ++points;
      c.min_x = std::min(c.min_x, p.x());
      c.max_x = std::max(c.max_x, p.x());
      c.min_y = std::min(c.min_y, p.y());
      c.max_y = std::max(c.max_y, p.y());
      const int gx = std::clamp(static_cast<int>(p.x() / width * o.grid), 0, o.grid - 1);
      const int gy = std::clamp(static_cast<int>(p.y() / height * o.grid), 0, o.grid - 1);
      cells[gy * o.grid + gx] = 1;
      const bool left = p.x() < cw, right = p.x() > width - 1 - cw, top = p.y() < ch, bottom = p.y() > height - 1 - ch;
      if (top && left) c.corner_covered[0] = true;
      if (top && right) c.corner_covered[1] = true;
      if (bottom && left) c.corner_covered[2] = true;
      if (bottom && right) c.corner_covered[3] = true;
    }
  Require(points > 0, "no corners to measure the image coverage of");
  c.cells_covered = static_cast<double>(std::count(cells.begin(), cells.end(), 1)) / cells.size();
  char buf[256];
  auto strip = [&](const char* what, double px, double size, const char* edge, double at) {
    if (px < o.border_fraction * size) return;
    std::snprintf(buf, sizeof(buf),
                  "no corner %s %s = %.0f px (%.0f%% of the image %s): distortion there is extrapolated, "
                  "add views with the target near that border",
                  what, edge, at, 100 * px / size, edge[0] == 'x' ? "width" : "height");
    c.warnings.push_back(buf);
  };
  strip("left of", c.min_x, width, "x", c.min_x);
  strip("right of", width - 1 - c.max_x, width, "x", c.max_x);
  strip("above", c.min_y, height, "y", c.min_y);
  strip("below", height - 1 - c.max_y, height, "y", c.max_y);
  const char* names[] = {"top-left", "top-right", "bottom-left", "bottom-right"};
  std::string missing;
  for (int i = 0; i < 4; ++i)
    if (!c.corner_covered[i]) missing += std::string(missing.empty() ? "" : ", ") + names[i];
  if (!missing.empty()) {
    std::snprintf(buf, sizeof(buf), "no corner in the %s %.0f%% x %.0f%% corner region(s) of the image",
                  missing.c_str(), 100 * o.corner_fraction, 100 * o.corner_fraction);
    c.warnings.push_back(buf);
  }
  return c;
}

namespace {

// "cam1_014.jpg" -> "cam1_": the file name without its extension and trailing number.
std::string NameStem(const std::string& file) {
  std::string stem = std::filesystem::path(file).stem().string();
  while (!stem.empty() && std::isdigit(static_cast<unsigned char>(stem.back()))) stem.pop_back();
  return stem;
}

}  // namespace

MixedCamerasCheck CheckMixedCameras(const std::vector<ViewObservations>& views, int width, int height,
                                    const MonoCalibrationResult& pooled, const MonoCalibrationOptions& used,
                                    const MixedCamerasOptions& o) {
  o.Check();
  MixedCamerasCheck c;
  std::map<std::string, std::vector<ViewObservations>> groups;
  for (const auto& v : views) groups[NameStem(v.file)].push_back(v);
  std::vector<std::pair<std::string, const std::vector<ViewObservations>*>> big;
  for (const auto& [stem, g] : groups)
    if (static_cast<int>(g.size()) >= o.min_views_per_group) big.emplace_back(stem, &g);
  if (big.size() < 2) return c;
  c.checked = true;
  MonoCalibrationOptions opt = used;
  opt.compute_std_dev = true;
  std::vector<MonoCalibrationResult> results;
  double sq = 0;
  int points = 0;
  for (const auto& [stem, g] : big) {
    c.groups.push_back("'" + stem + "' (" + std::to_string(g->size()) + " views)");
    results.push_back(CalibrateCamera(*g, width, height, opt));
    sq += results.back().rms_px * results.back().rms_px * results.back().points_used;
    points += results.back().points_used;
  }
  c.pooled_rms_px = pooled.rms_px;
  c.groups_rms_px = std::sqrt(sq / std::max(1, points));
  // The largest difference of fx, fy, cx, cy between two groups, in combined std devs.
  double worst = 0;
  int worst_param = 0;
  size_t wa = 0, wb = 1;
  for (size_t a = 0; a < results.size(); ++a)
    for (size_t b = a + 1; b < results.size(); ++b)
      for (int i = 0; i < 4; ++i) {
        const double sd = std::hypot(results[a].std_dev[i], results[b].std_dev[i]);
        const double z = sd > 0 ? std::abs(results[a].camera.params()[i] - results[b].camera.params()[i]) / sd : 0;
        if (z > worst) { worst = z; worst_param = i; wa = a; wb = b; }
      }
  // Frame numbers shared by the two groups compared.
  auto numbers = [](const std::vector<ViewObservations>& g) {
    std::set<std::string> out;
    for (const auto& v : g) {
      const std::string stem = std::filesystem::path(v.file).stem().string();
      size_t i = stem.size();
      while (i > 0 && std::isdigit(static_cast<unsigned char>(stem[i - 1]))) --i;
      if (i < stem.size()) out.insert(stem.substr(i));
    }
    return out;
  };
  const auto na = numbers(*big[wa].second), nb = numbers(*big[wb].second);
  for (const auto& x : na) c.shared_numbers += nb.count(x);
  const bool rms_worse = c.pooled_rms_px > o.rms_ratio * c.groups_rms_px;
  const bool paired_names = c.shared_numbers >= o.min_views_per_group;
  c.looks_mixed = rms_worse || worst > o.param_sigmas || paired_names;
  if (c.looks_mixed) {
    char buf[600];
    std::snprintf(buf, sizeof(buf),
                  "the images look like more than one camera: '%s' and '%s'%s calibrate to %s %.2f and %.2f px (%.1f "
                  "of their combined std devs apart), and one model for all fits with RMS %.3f px against %.3f px with "
                  "one per group; calibrate each camera's images alone",
                  big[wa].first.c_str(), big[wb].first.c_str(),
                  paired_names ? (" (" + std::to_string(c.shared_numbers) + " frame numbers under both names)").c_str()
                               : "",
                  IntrinsicNames()[worst_param], results[wa].camera.params()[worst_param],
                  results[wb].camera.params()[worst_param], worst, c.pooled_rms_px, c.groups_rms_px);
    c.warning = buf;
  }
  return c;
}

}  // namespace flexvi
