#include "flexvi/calib/stereo_cross_validation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "flexvi/calib/board_extent.h"
#include "flexvi/calib/cross_validation_runs.h"
#include "flexvi/core/error.h"
#include "flexvi/core/parallel.h"

namespace flexvi {

namespace {

using cross_validation::FillRatio;
using cross_validation::MeanSd;
using cross_validation::SharedCorners;

std::vector<ViewObservations> Side(const std::vector<StereoPairObservations>& pairs, bool left) {
  std::vector<ViewObservations> v;
  for (const auto& p : pairs) v.push_back({left ? p.left_file : p.right_file, p.object_points, left ? p.left_points : p.right_points});
  return v;
}

// A part's rig from its own pairs: each camera from its views (a flat board, no rejection:
// a start only), then the joint solve.
StereoCalibrationResult CalibratePart(const std::vector<StereoPairObservations>& pairs, int width, int height,
                                      const StereoCalibrationOptions& o) {
  MonoCalibrationOptions start = o.mono;
  start.estimate_board_warp = false;
  start.outlier_sigmas = 0;
  const Camera left = CalibrateCamera(Side(pairs, true), width, height, start).camera;
  const Camera right = CalibrateCamera(Side(pairs, false), width, height, start).camera;
  return CalibrateStereo(pairs, left, right, o);
}

// Per-coordinate corner noise of each camera in a rig's fit: the squared residuals over the
// degrees of freedom, the parameters shared out over the two cameras' coordinates.
void NoiseSigmas(const StereoCalibrationResult& r, const std::vector<StereoPairObservations>& pairs,
                 const StereoCalibrationOptions& o, double* left, double* right) {
  double ss[2] = {0, 0};
  double n[2] = {0, 0};
  int used = 0;
  for (size_t i = 0; i < r.pairs.size(); ++i) {
    const StereoPairReport& p = r.pairs[i];
    if (!p.used) continue;
    ++used;
    const double nl = pairs[i].object_points.size() - p.left_rejected.size();
    const double nr = pairs[i].object_points.size() - p.right_rejected.size();
    ss[0] += p.left_rms_px * p.left_rms_px * nl;
    ss[1] += p.right_rms_px * p.right_rms_px * nr;
    n[0] += nl;
    n[1] += nr;
  }
  const int free_intrinsics =
      o.fix_intrinsics ? 0 : kNumIntrinsics - static_cast<int>(ConstantIntrinsicIndices(o.mono).size());
  const double params = 2.0 * free_intrinsics + 6.0 * used + 6 + (r.board_warp_estimated ? 2 : 0);
  const double coords = 2 * (n[0] + n[1]);
  Require(coords > params, "a part has no more corner coordinates than parameters: use more pairs a part");
  const double keep = 1 - params / coords;
  *left = std::sqrt(ss[0] / (2 * n[0] * keep));
  *right = std::sqrt(ss[1] / (2 * n[1] * keep));
}

// Where the right camera of `r` sees the point at depth z on the ray of left pixel q.
bool Transfer(const StereoCalibrationResult& r, const Eigen::Vector2d& q, double z, Eigen::Vector2d* out) {
  try {
    const Eigen::Vector2d x = r.left.Unproject(q);
    *out = r.right.Project(r.T_right_left * Eigen::Vector3d(x.x() * z, x.y() * z, z));
    return out->allFinite();
  } catch (const Error&) {
    return false;  // a pixel one model cannot unproject: not compared
  }
}

double RigDifference(const StereoCalibrationResult& a, const StereoCalibrationResult& b,
                     const std::vector<Eigen::Vector2d>& pixels, double z, int* compared) {
  double sum = 0;
  int n = 0;
  for (const auto& q : pixels) {
    Eigen::Vector2d qa, qb;
    if (!Transfer(a, q, z, &qa) || !Transfer(b, q, z, &qb)) continue;
    sum += (qa - qb).norm();
    ++n;
  }
  Require(n > 0, "the parts' rigs map no left pixel into the right image: the rigs do not overlap");
  if (compared) *compared = n;
  return sum / n;
}

std::string Times(double ratio) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2fx", ratio);
  return text;
}

}  // namespace

void StereoCrossValidationOptions::Check() const {
  cross_validation::CheckRunOptions(parts, min_pairs_per_part, "pairs", min_runs, max_runs, target_relative_se,
                                    threads, cell_px, max_pixels);
  Require(std::isfinite(transfer_depth) && transfer_depth >= 0, "the comparison depth must be 0 or positive");
  calibration.Check();
  compare.Check();
}

StereoCrossValidationResult CrossValidateStereo(const std::vector<StereoPairObservations>& pairs, int width,
                                                int height, const StereoCrossValidationOptions& o) {
  o.Check();
  CrossValidationOptions split_options;
  split_options.split = o.split;
  split_options.parts = o.parts;
  split_options.min_views_per_part = o.min_pairs_per_part;
  const std::vector<std::vector<int>> split = SplitViews(static_cast<int>(pairs.size()), split_options, true);
  StereoCalibrationOptions calib = o.calibration;
  calib.mono.compute_std_dev = false;
  calib.mono.threads = 1;
  calib.metric_focal_scale = false;
  const int threads = o.threads > 0 ? o.threads : DefaultThreadCount();
  const int k = o.parts;
  StereoCrossValidationResult out;
  out.parts.resize(k);
  std::vector<std::vector<StereoPairObservations>> part_pairs(k);
  for (int p = 0; p < k; ++p) {
    out.parts[p].pairs = split[p];
    for (int i : split[p]) part_pairs[p].push_back(pairs[i]);
  }
  StereoCalibrationResult all;
  ParallelFor(k + 1, threads, [&](size_t p) {
    if (static_cast<int>(p) == k) {
      all = CalibratePart(pairs, width, height, calib);
    } else {
      out.parts[p].result = CalibratePart(part_pairs[p], width, height, calib);
    }
  });
  for (int p = 0; p < k; ++p)
    NoiseSigmas(out.parts[p].result, part_pairs[p], calib, &out.parts[p].left_sigma_px, &out.parts[p].right_sigma_px);
  BoardExtent extent = BoardExtent::Empty();
  for (const auto& pr : pairs)
    for (const auto& x : pr.object_points) extent.Include(x);
  // The boards' median distance from the left camera (the pairs the rig used).
  out.transfer_depth = o.transfer_depth;
  if (out.transfer_depth <= 0) {
    std::vector<double> z;
    const Eigen::Vector3d centre(0.5 * (extent.x_min + extent.x_max), 0.5 * (extent.y_min + extent.y_max), 0);
    for (size_t i = 0; i < pairs.size(); ++i)
      if (all.pairs[i].used) z.push_back((all.T_left_target[i] * centre).z());
    Require(!z.empty(), "the rig of all pairs used none of them");
    std::nth_element(z.begin(), z.begin() + z.size() / 2, z.end());
    out.transfer_depth = z[z.size() / 2];
  }

  const double cell = o.cell_px > 0 ? o.cell_px : width / 40.0;
  std::vector<std::vector<Eigen::Vector2d>> left_pixels, right_pixels;
  for (int a = 0; a < k; ++a)
    for (int b = a + 1; b < k; ++b) {
      left_pixels.push_back(
          SharedCorners(Side(part_pairs[a], true), Side(part_pairs[b], true), width, height, cell, o.max_pixels));
      right_pixels.push_back(
          SharedCorners(Side(part_pairs[a], false), Side(part_pairs[b], false), width, height, cell, o.max_pixels));
      Require(left_pixels.back().size() >= 10 && right_pixels.back().size() >= 10,
              "parts " + std::to_string(a + 1) + " and " + std::to_string(b + 1) +
                  " observed no common region of the images: split otherwise (--split interleaved) or take pairs "
                  "covering the images in each part");
    }
  // The three measures of every pair of parts, flattened: [pair * 3 + {left, right, rig}].
  const auto measures = [&](const std::vector<const StereoCalibrationResult*>& rigs, std::vector<int>* counts) {
    std::vector<double> m;
    int i = 0;
    for (int a = 0; a < k; ++a)
      for (int b = a + 1; b < k; ++b, ++i) {
        const ProjectionDifference l = CompareCamerasAt(rigs[a]->left, rigs[b]->left, left_pixels[i], o.compare);
        const ProjectionDifference r = CompareCamerasAt(rigs[a]->right, rigs[b]->right, right_pixels[i], o.compare);
        int rig_pixels = 0;
        m.push_back(l.mean_px);
        m.push_back(r.mean_px);
        m.push_back(RigDifference(*rigs[a], *rigs[b], left_pixels[i], out.transfer_depth, &rig_pixels));
        if (counts) {
          counts->push_back(l.pixels_compared);
          counts->push_back(r.pixels_compared);
          counts->push_back(rig_pixels);
        }
      }
    return m;
  };
  std::vector<const StereoCalibrationResult*> observed_rigs;
  for (const auto& p : out.parts) observed_rigs.push_back(&p.result);
  std::vector<int> counts;
  const std::vector<double> observed = measures(observed_rigs, &counts);
  const int num_pairs = static_cast<int>(observed.size() / 3);

  // Noise-only runs: run r's noise comes from (seed, r, part) alone.
  const auto run_one = [&](int r) {
    std::vector<StereoCalibrationResult> rigs(k);
    for (int p = 0; p < k; ++p) {
      std::seed_seq seq{static_cast<uint32_t>(o.seed), static_cast<uint32_t>(o.seed >> 32), static_cast<uint32_t>(r),
                        static_cast<uint32_t>(p)};
      std::mt19937_64 rng(seq);
      std::normal_distribution<double> left_noise(0.0, out.parts[p].left_sigma_px);
      std::normal_distribution<double> right_noise(0.0, out.parts[p].right_sigma_px);
      std::vector<StereoPairObservations> sim;
      const StereoCalibrationResult& observed_part = out.parts[p].result;
      for (size_t j = 0; j < split[p].size(); ++j) {
        // The pairs the part's own rig used: a pair its gate rejected (a board that moved
        // between the exposures) is not evidence the simulation may have.
        if (!observed_part.pairs[j].used) continue;
        const int i = split[p][j];
        StereoPairObservations s;
        s.left_file = pairs[i].left_file;
        s.right_file = pairs[i].right_file;
        s.object_points = pairs[i].object_points;
        for (const auto& x : s.object_points) {
          const Eigen::Vector3d xl =
              all.T_left_target[i] * (all.board_warp_estimated ? extent.Warped(x, all.board_warp) : x);
          Eigen::Vector2d ql = all.left.Project(xl), qr = all.right.Project(all.T_right_left * xl);
          ql += Eigen::Vector2d(left_noise(rng), left_noise(rng));
          qr += Eigen::Vector2d(right_noise(rng), right_noise(rng));
          s.left_points.push_back(ql);
          s.right_points.push_back(qr);
        }
        sim.push_back(std::move(s));
      }
      rigs[p] = CalibrateStereo(sim, all.left, all.right, calib);
    }
    std::vector<const StereoCalibrationResult*> ptrs;
    for (const auto& r : rigs) ptrs.push_back(&r);
    return measures(ptrs, nullptr);
  };
  const std::vector<std::vector<double>> runs = cross_validation::NoiseOnlyRuns(
      run_one, o.min_runs, o.max_runs, o.target_relative_se, threads, o.progress, &out.failed_runs);
  out.runs = static_cast<int>(runs.size());
  Require(out.runs >= 2, "the noise-only recalibrations failed (" + std::to_string(out.failed_runs) +
                             " runs): the parts' geometry does not calibrate reliably; use more pairs a part");

  const auto fill = [&](int pair, int measure, CrossValidationPair* c) {
    std::vector<double> x;
    for (const auto& r : runs) x.push_back(r[pair * 3 + measure]);
    c->observed_px = observed[pair * 3 + measure];
    c->pixels = counts[pair * 3 + measure];
    FillRatio(x, c);
  };
  int i = 0;
  for (int a = 0; a < k; ++a)
    for (int b = a + 1; b < k; ++b, ++i) {
      StereoCrossValidationPair p;
      p.part_a = a;
      p.part_b = b;
      CrossValidationPair* m[3] = {&p.left, &p.right, &p.rig};
      for (int j = 0; j < 3; ++j) {
        m[j]->part_a = a;
        m[j]->part_b = b;
        fill(i, j, m[j]);
      }
      out.pairs.push_back(p);
    }
  // The means over the pairs of parts.
  CrossValidationPair* overall[3] = {&out.overall.left, &out.overall.right, &out.overall.rig};
  std::vector<double> all_means;
  for (int j = 0; j < 3; ++j) {
    std::vector<double> x;
    for (const auto& r : runs) {
      double m = 0;
      for (int pr = 0; pr < num_pairs; ++pr) m += r[pr * 3 + j] / num_pairs;
      x.push_back(m);
    }
    for (int pr = 0; pr < num_pairs; ++pr) {
      overall[j]->observed_px += observed[pr * 3 + j] / num_pairs;
      overall[j]->pixels += counts[pr * 3 + j];
    }
    FillRatio(x, overall[j]);
  }
  for (const auto& r : runs) {
    double m = 0;
    for (double v : r) m += v / r.size();
    all_means.push_back(m);
  }
  const cross_validation::Stats s = MeanSd(all_means);
  out.noise_only_relative_se = s.mean > 0 ? s.sd / std::sqrt(double(out.runs)) / s.mean : 0;

  const CrossValidationPair& l = out.overall.left;
  const CrossValidationPair& r = out.overall.right;
  const CrossValidationPair& g = out.overall.rig;
  const auto agrees = [](const CrossValidationPair& c) { return c.ratio - 1 <= 2 * c.ratio_se; };
  char buf[400];
  if (agrees(l) && agrees(r) && agrees(g)) {
    std::snprintf(buf, sizeof buf,
                  "the parts agree as noise explains (left camera %s, right %s, rig %s, each within 2 standard "
                  "errors of 1): no model error seen",
                  Times(l.ratio).c_str(), Times(r.ratio).c_str(), Times(g.ratio).c_str());
  } else {
    std::snprintf(buf, sizeof buf,
                  "the parts disagree more than noise explains (left camera %s, right %s, rig %s; model error about "
                  "%.2f, %.2f and %.2f px): the lens model or the board shape does not fit",
                  Times(l.ratio).c_str(), Times(r.ratio).c_str(), Times(g.ratio).c_str(), l.model_error_px,
                  r.model_error_px, g.model_error_px);
  }
  out.verdict = buf;
  return out;
}

}  // namespace flexvi
