#include "flexvi/calib/cross_validation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <set>

#include "flexvi/calib/board_extent.h"
#include "flexvi/calib/cross_validation_runs.h"
#include "flexvi/core/error.h"
#include "flexvi/core/parallel.h"

namespace flexvi {

using cross_validation::FillRatio;
using cross_validation::MeanSd;
using cross_validation::SharedCorners;
using cross_validation::Stats;

namespace {

bool NothingFixed(const MonoCalibrationOptions& o) {
  MonoCalibrationOptions free;
  free.model = o.model;
  return ConstantIntrinsicIndices(o) == ConstantIntrinsicIndices(free);
}

// Per-axis corner noise of a fit: the squared residuals over the residuals' degrees of
// freedom (2 a point, less the free intrinsics, 6 a pose and the bow).
double NoiseSigma(const MonoCalibrationResult& r, const MonoCalibrationOptions& o) {
  const int free_intrinsics = kNumIntrinsics - static_cast<int>(ConstantIntrinsicIndices(o).size());
  const int params = free_intrinsics + 6 * static_cast<int>(r.views.size()) + (r.board_warp_estimated ? 2 : 0);
  const double dof = 2.0 * r.points_used - params;
  Require(dof > 0, "a part has no more corner coordinates than parameters: use more views a part");
  return std::sqrt(r.rms_px * r.rms_px * r.points_used / dof);
}

// A part's views without model error: projected by the calibration of all the views
// (`truth`: its camera, bow and these views' poses) plus Gaussian noise of the part's
// level a coordinate. One camera for every part: the parts' own cameras would carry their
// observed difference into the reference.
std::vector<ViewObservations> SimulatedViews(const std::vector<ViewObservations>& views,
                                             const std::vector<int>& indices, const MonoCalibrationResult& truth,
                                             const BoardExtent& extent, double sigma, std::mt19937_64* rng) {
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<ViewObservations> out(indices.size());
  for (size_t k = 0; k < indices.size(); ++k) {
    const ViewObservations& v = views[indices[k]];
    out[k].file = v.file;
    out[k].object_points = v.object_points;
    out[k].image_points.reserve(v.object_points.size());
    for (const auto& x : v.object_points) {
      const Eigen::Vector3d xw = truth.board_warp_estimated ? extent.Warped(x, truth.board_warp) : x;
      Eigen::Vector2d q = truth.camera.Project(truth.views[indices[k]].T_camera_target * xw);
      q.x() += noise(*rng);
      q.y() += noise(*rng);
      out[k].image_points.push_back(q);
    }
  }
  return out;
}

std::vector<ViewObservations> Select(const std::vector<ViewObservations>& views, const std::vector<int>& idx) {
  std::vector<ViewObservations> out;
  out.reserve(idx.size());
  for (int i : idx) out.push_back(views[i]);
  return out;
}

}  // namespace

void CrossValidationOptions::Check() const {
  cross_validation::CheckRunOptions(parts, min_views_per_part, "views", min_runs, max_runs, target_relative_se,
                                    threads, cell_px, max_pixels);
  calibration.Check();
  compare.Check();
}

std::vector<std::vector<int>> SplitViews(int n, const CrossValidationOptions& o, bool pairs) {
  o.Check();
  const std::string unit = pairs ? " pairs" : " views";
  Require(n >= o.parts * o.min_views_per_part,
          std::to_string(n) + unit + " cannot be split into " + std::to_string(o.parts) + " parts of at least " +
              std::to_string(o.min_views_per_part) + unit + ": " +
              (n / o.min_views_per_part >= 2
                   ? "use fewer parts (at most " + std::to_string(n / o.min_views_per_part) + ") or more images"
                   : "take at least " + std::to_string(2 * o.min_views_per_part) +
                         (pairs ? " pairs showing the target in both images" : " images showing the target")));
  std::vector<std::vector<int>> parts(o.parts);
  for (int i = 0; i < n; ++i) {
    const int p = o.split == ViewSplit::kInterleaved ? i % o.parts : static_cast<int>(int64_t(i) * o.parts / n);
    parts[p].push_back(i);
  }
  return parts;
}

std::string CrossValidationVerdict(const CrossValidationPair& c) {
  char buf[256];
  if (c.ratio - 1 <= 2 * c.ratio_se) {
    std::snprintf(buf, sizeof buf, "the parts agree as noise explains (%.2fx, within 2 standard errors of 1): no "
                                   "model error seen", c.ratio);
  } else {
    std::snprintf(buf, sizeof buf, "the parts disagree %.1fx more than noise explains: the lens model or the board "
                                   "shape does not fit (model error about %.2f px)", c.ratio, c.model_error_px);
  }
  return buf;
}

CrossValidationResult CrossValidateCamera(const std::vector<ViewObservations>& views, int width, int height,
                                          const CrossValidationOptions& o) {
  const std::vector<std::vector<int>> split = SplitViews(static_cast<int>(views.size()), o);
  MonoCalibrationOptions calib = o.calibration;
  calib.compute_std_dev = false;
  calib.threads = 1;
  const bool from_fit = NothingFixed(calib);
  const int threads = o.threads > 0 ? o.threads : DefaultThreadCount();
  const int k = o.parts;
  CrossValidationResult out;
  out.parts.resize(k);
  std::vector<std::vector<ViewObservations>> part_views(k);
  for (int p = 0; p < k; ++p) {
    out.parts[p].views = split[p];
    part_views[p] = Select(views, split[p]);
  }
  // The parts, and all the views together (the noise-only runs' truth).
  MonoCalibrationResult all;
  ParallelFor(k + 1, threads, [&](size_t p) {
    if (static_cast<int>(p) == k) {
      all = CalibrateCamera(views, width, height, calib);
      return;
    }
    CrossValidationPart& part = out.parts[p];
    part.result = CalibrateCamera(part_views[p], width, height, calib);
    part.rms_px = part.result.rms_px;
  });
  BoardExtent extent = BoardExtent::Empty();
  for (const auto& v : views)
    for (const auto& x : v.object_points) extent.Include(x);
  for (int p = 0; p < k; ++p) out.parts[p].noise_sigma_px = NoiseSigma(out.parts[p].result, calib);

  // The pairs and the corners each compares (the same for the noise-only runs: their
  // geometry is the parts').
  const double cell = o.cell_px > 0 ? o.cell_px : width / 40.0;
  std::vector<std::vector<Eigen::Vector2d>> pixels;
  for (int a = 0; a < k; ++a)
    for (int b = a + 1; b < k; ++b) {
      CrossValidationPair pair;
      pair.part_a = a;
      pair.part_b = b;
      pixels.push_back(SharedCorners(part_views[a], part_views[b], width, height, cell, o.max_pixels));
      Require(pixels.back().size() >= 10, "parts " + std::to_string(a + 1) + " and " + std::to_string(b + 1) +
                                              " observed no common region of the image: split otherwise "
                                              "(--split interleaved) or take images covering the image in each part");
      const ProjectionDifference d =
          CompareCamerasAt(out.parts[a].result.camera, out.parts[b].result.camera, pixels.back(), o.compare);
      pair.pixels = d.pixels_compared;
      pair.observed_px = d.mean_px;
      out.pairs.push_back(pair);
    }
  const int num_pairs = static_cast<int>(out.pairs.size());

  // Noise-only runs: run r's noise comes from (seed, r, part) alone.
  std::vector<std::vector<double>> run_pairs;  // [run][pair], empty: failed
  const auto run_one = [&](int r) {
    std::vector<Camera> cams(k);
    for (int p = 0; p < k; ++p) {
      std::seed_seq seq{static_cast<uint32_t>(o.seed), static_cast<uint32_t>(o.seed >> 32), static_cast<uint32_t>(r),
                        static_cast<uint32_t>(p)};
      std::mt19937_64 rng(seq);
      const auto sim = SimulatedViews(views, split[p], all, extent, out.parts[p].noise_sigma_px, &rng);
      cams[p] = from_fit ? CalibrateCameraFrom(all.camera, sim, calib).camera
                         : CalibrateCamera(sim, width, height, calib).camera;
    }
    std::vector<double> d;
    int i = 0;
    for (int a = 0; a < k; ++a)
      for (int b = a + 1; b < k; ++b, ++i) d.push_back(CompareCamerasAt(cams[a], cams[b], pixels[i], o.compare).mean_px);
    return d;
  };
  run_pairs = cross_validation::NoiseOnlyRuns(run_one, o.min_runs, o.max_runs, o.target_relative_se, threads,
                                              o.progress, &out.failed_runs);
  std::vector<double> overall;
  for (const auto& r : run_pairs) {
    double m = 0;
    for (double v : r) m += v;
    overall.push_back(m / r.size());
  }
  out.runs = static_cast<int>(run_pairs.size());
  Require(out.runs >= 2, "the noise-only recalibrations failed (" + std::to_string(out.failed_runs) +
                             " runs): the parts' geometry does not calibrate reliably; use more views a part");
  for (int i = 0; i < num_pairs; ++i) {
    std::vector<double> x;
    for (const auto& r : run_pairs) x.push_back(r[i]);
    FillRatio(x, &out.pairs[i]);
  }
  out.overall.pixels = 0;
  for (const auto& p : out.pairs) {
    out.overall.observed_px += p.observed_px / num_pairs;
    out.overall.pixels += p.pixels;
  }
  FillRatio(overall, &out.overall);
  out.noise_only_relative_se = out.overall.noise_only_sd_px / std::sqrt(double(out.runs)) / out.overall.noise_only_px;
  out.verdict = CrossValidationVerdict(out.overall);
  return out;
}

}  // namespace flexvi

namespace flexvi::cross_validation {

namespace {
// Runs after the first min_runs are checked in blocks of this many: the stopping point
// depends on the runs' results only, not on the threads.
constexpr int kRunBlock = 10;
}  // namespace

Stats MeanSd(const std::vector<double>& x) {
  Stats s;
  if (x.empty()) return s;
  for (double v : x) s.mean += v;
  s.mean /= x.size();
  if (x.size() > 1) {
    double ss = 0;
    for (double v : x) ss += (v - s.mean) * (v - s.mean);
    s.sd = std::sqrt(ss / (x.size() - 1));
  }
  return s;
}

std::vector<Eigen::Vector2d> SharedCorners(const std::vector<ViewObservations>& a,
                                           const std::vector<ViewObservations>& b, int width, int height,
                                           double cell, int max_pixels) {
  const int cols = std::max(1, static_cast<int>(std::ceil(width / cell)));
  const int rows = std::max(1, static_cast<int>(std::ceil(height / cell)));
  const auto cell_of = [&](const Eigen::Vector2d& q) {
    const int c = std::clamp(static_cast<int>(q.x() / cell), 0, cols - 1);
    const int r = std::clamp(static_cast<int>(q.y() / cell), 0, rows - 1);
    return r * cols + c;
  };
  std::vector<char> in_a(cols * rows, 0), in_b(cols * rows, 0);
  for (const auto& v : a)
    for (const auto& q : v.image_points) in_a[cell_of(q)] = 1;
  for (const auto& v : b)
    for (const auto& q : v.image_points) in_b[cell_of(q)] = 1;
  std::vector<Eigen::Vector2d> shared;
  for (const auto* part : {&a, &b})
    for (const auto& v : *part)
      for (const auto& q : v.image_points) {
        const int i = cell_of(q);
        if (in_a[i] && in_b[i]) shared.push_back(q);
      }
  if (static_cast<int>(shared.size()) <= max_pixels) return shared;
  std::vector<Eigen::Vector2d> thinned;
  thinned.reserve(max_pixels);
  for (int k = 0; k < max_pixels; ++k) thinned.push_back(shared[static_cast<size_t>(k) * shared.size() / max_pixels]);
  return thinned;
}

std::vector<std::vector<double>> NoiseOnlyRuns(const std::function<std::vector<double>(int)>& run_one, int min_runs,
                                               int max_runs, double target_relative_se, int threads,
                                               const ProgressFn& progress, int* failed) {
  std::vector<std::vector<double>> runs;
  std::vector<double> means;
  int done = 0;
  while (done < max_runs) {
    const int block = std::min(max_runs - done, done == 0 ? min_runs : kRunBlock);
    std::vector<std::vector<double>> results(block);
    ParallelFor(block, threads, [&](size_t i) {
      try {
        results[i] = run_one(done + static_cast<int>(i));
      } catch (const Error&) {
        results[i].clear();  // a simulated part that did not calibrate: left out, counted
      }
    });
    for (auto& r : results) {
      if (r.empty()) {
        ++*failed;
        continue;
      }
      double m = 0;
      for (double v : r) m += v;
      means.push_back(m / r.size());
      runs.push_back(std::move(r));
    }
    done += block;
    if (progress) progress("noise-only runs", done, max_runs);
    const Stats s = MeanSd(means);
    if (means.size() >= 2 && s.mean > 0 && s.sd / std::sqrt(double(means.size())) < target_relative_se * s.mean)
      break;
  }
  return runs;
}

void CheckRunOptions(int parts, int min_per_part, const char* unit, int min_runs, int max_runs,
                     double target_relative_se, int threads, double cell_px, int max_pixels) {
  Require(parts >= 2 && parts <= 1000, "cross-validation needs 2..1000 parts");
  Require(min_per_part >= 3, std::string("a part needs at least 3 ") + unit);
  Require(min_runs >= 2 && max_runs >= min_runs && max_runs <= 100000,
          "the noise-only runs must be at least 2 (and at most 100000)");
  Require(std::isfinite(target_relative_se) && target_relative_se > 0 && target_relative_se < 1,
          "the target standard error must be between 0 and 1");
  Require(threads >= 0, "threads must be 0 (all cores) or positive");
  Require(std::isfinite(cell_px) && cell_px >= 0, "the cell size must be 0 or positive");
  Require(max_pixels >= 10, "at least 10 pixels must be compared");
}

void FillRatio(const std::vector<double>& runs, CrossValidationPair* p) {
  const Stats s = MeanSd(runs);
  p->noise_only_px = s.mean;
  p->noise_only_sd_px = s.sd;
  Require(s.mean > 1e-12, "the parts fit their corners exactly (zero residuals): there is no noise to compare with");
  p->ratio = p->observed_px / s.mean;
  p->ratio_se = s.sd / s.mean * std::sqrt(1 + p->ratio * p->ratio / runs.size());
  p->model_error_px = std::sqrt(std::max(0.0, p->observed_px * p->observed_px - s.mean * s.mean));
}

}  // namespace flexvi::cross_validation
