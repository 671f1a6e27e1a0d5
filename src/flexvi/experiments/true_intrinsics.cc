#include "flexvi/experiments/true_intrinsics.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <set>

#include "flexvi/core/error.h"
#include "flexvi/core/parallel.h"

namespace flexvi {

const std::array<const char*, kTrueIntrinsicsColumns>& TrueIntrinsicsColumnNames() {
  static const std::array<const char*, kTrueIntrinsicsColumns> names = {
      "rms", "fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
  return names;
}

void TrueIntrinsicsOptions::Check() const {
  Require(subset_size >= 3, "subsets need at least 3 images");
  Require(num_subsets >= 2, "at least 2 subsets are needed to fit a distribution");
  Require(reject_sigmas >= 1, "the rejection band must be at least 1 sigma");
  calibration.Check();
}

namespace {

double Combinations(int n, int k) {
  double c = 1;
  for (int i = 1; i <= k; ++i) c = c * (n - k + i) / i;
  return c;
}

}  // namespace

std::vector<std::vector<int>> DrawDistinctSubsets(int total, int size, int count, uint64_t seed) {
  Require(size >= 1 && size <= total, "subset size " + std::to_string(size) + " is larger than the " +
                                          std::to_string(total) + " usable views");
  std::vector<std::vector<int>> out;
  if (Combinations(total, size) <= count) {
    std::vector<int> c(size);
    for (int i = 0; i < size; ++i) c[i] = i;
    while (true) {
      out.push_back(c);
      int i = size - 1;
      while (i >= 0 && c[i] == total - size + i) --i;
      if (i < 0) break;
      ++c[i];
      for (int j = i + 1; j < size; ++j) c[j] = c[j - 1] + 1;
    }
    return out;
  }
  std::mt19937_64 rng(seed);
  std::set<std::vector<int>> seen;
  std::vector<int> all(total);
  for (int i = 0; i < total; ++i) all[i] = i;
  while (static_cast<int>(out.size()) < count) {
    // Partial Fisher-Yates with the engine's raw output: the same subsets on every platform.
    for (int i = 0; i < size; ++i) {
      const int j = i + static_cast<int>(rng() % static_cast<uint64_t>(total - i));
      std::swap(all[i], all[j]);
    }
    std::vector<int> s(all.begin(), all.begin() + size);
    std::sort(s.begin(), s.end());
    if (seen.insert(s).second) out.push_back(s);
  }
  return out;
}

TrueIntrinsicsResult EstimateTrueIntrinsics(const std::vector<ViewObservations>& views, int width,
                                            int height, const TrueIntrinsicsOptions& o,
                                            const ProgressFn& progress) {
  o.Check();
  Require(static_cast<int>(views.size()) >= o.subset_size,
          "only " + std::to_string(views.size()) + " views show the target; subsets of " +
              std::to_string(o.subset_size) + " need at least that many (use smaller subsets)");
  TrueIntrinsicsResult r;
  r.subsets = DrawDistinctSubsets(static_cast<int>(views.size()), o.subset_size, o.num_subsets, o.seed);
  const size_t m = r.subsets.size();
  r.runs.assign(m, {});
  std::vector<std::string> errors(m);
  MonoCalibrationOptions co = o.calibration;
  co.threads = 1;
  MonoCalibrationOptions nothing_fixed;
  nothing_fixed.model = co.model;
  std::optional<Camera> start;
  if (o.start_from_all_views && ConstantIntrinsicIndices(co) == ConstantIntrinsicIndices(nothing_fixed)) {
    MonoCalibrationOptions all = co;
    all.compute_std_dev = false;
    try {
      start = CalibrateCamera(views, width, height, all).camera;
    } catch (const Error&) {
      if (co.interrupted && co.interrupted()) throw;
      // All views together fail to calibrate: each subset starts from its closed form.
    }
  }
  r.subset_start = start ? "the calibration of all " + std::to_string(views.size()) + " views"
                         : "Zhang's closed form";
  std::atomic<size_t> done{0};
  ParallelFor(m, o.threads > 0 ? o.threads : DefaultThreadCount(), [&](size_t i) {
    std::vector<ViewObservations> subset;
    for (int k : r.subsets[i]) subset.push_back(views[k]);
    auto& row = r.runs[i];
    try {
      const auto c = start ? CalibrateCameraFrom(*start, subset, co) : CalibrateCamera(subset, width, height, co);
      row[0] = c.rms_px;
      for (int k = 0; k < 9; ++k) row[1 + k] = c.camera.params()[k];
    } catch (const Error& e) {
      row.fill(std::numeric_limits<double>::quiet_NaN());
      errors[i] = e.what();
    }
    const size_t n = ++done;
    if (progress) progress("subset calibrations", n, m);
  });
  for (size_t i = 0; i < m; ++i)
    if (!errors[i].empty()) r.failures.push_back("subset " + std::to_string(i) + ": " + errors[i]);
  r.kept.assign(m, 0);
  for (size_t i = 0; i < m; ++i) r.kept[i] = std::isfinite(r.runs[i][0]);
  // Fit, drop runs outside the band in any parameter, refit, until none is dropped.
  for (;; ++r.rounds) {
    int n = 0;
    for (size_t i = 0; i < m; ++i) n += r.kept[i];
    Require(n >= 2, "fewer than 2 subset calibrations succeeded: the images do not support subsets of this size");
    for (int c = 0; c < kTrueIntrinsicsColumns; ++c) {
      double mean = 0, var = 0;
      for (size_t i = 0; i < m; ++i) if (r.kept[i]) mean += r.runs[i][c] / n;
      for (size_t i = 0; i < m; ++i) if (r.kept[i]) var += (r.runs[i][c] - mean) * (r.runs[i][c] - mean) / (n - 1);
      r.fits[c].mean = mean;
      r.fits[c].std = std::sqrt(var);
    }
    int dropped = 0;
    for (size_t i = 0; i < m; ++i) {
      if (!r.kept[i]) continue;
      bool out = false;
      for (int c = 0; c < kTrueIntrinsicsColumns; ++c) {
        if (std::abs(r.runs[i][c] - r.fits[c].mean) > o.reject_sigmas * r.fits[c].std) {
          ++r.fits[c].outside;
          out = true;
        }
      }
      if (out) { r.kept[i] = 0; ++dropped; }
    }
    if (dropped == 0) break;
  }
  r.runs_kept = 0;
  for (size_t i = 0; i < m; ++i) r.runs_kept += r.kept[i];
  r.runs_dropped = static_cast<int>(m) - r.runs_kept - static_cast<int>(r.failures.size());
  std::array<double, kNumIntrinsics> p{};
  for (int k = 0; k < 9; ++k) p[k] = r.fits[1 + k].mean;
  r.camera = Camera(width, height, DistortionModel::kOpenCV5, p);
  // The subsets together use every image about equally, so the means are about as precise
  // as one calibration on all N images; a calibration's spread falls as 1 / sqrt(images),
  // hence the n-image subsets' spread times sqrt(n / N). Checked against the scatter of
  // disjoint image sets in TrueIntrinsicsRealTest.
  const double to_all = std::sqrt(static_cast<double>(o.subset_size) / static_cast<double>(views.size()));
  for (auto& fit : r.fits) fit.std_of_mean = fit.std * to_all;
  r.std_of_mean_method = "spread of the " + std::to_string(r.runs_kept) + " kept " + std::to_string(o.subset_size) +
                         "-image subset calibrations x sqrt(" + std::to_string(o.subset_size) + " / " +
                         std::to_string(views.size()) + " images)";
  return r;
}

}  // namespace flexvi
