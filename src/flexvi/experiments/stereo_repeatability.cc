#include "flexvi/experiments/stereo_repeatability.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "flexvi/core/error.h"
#include "flexvi/core/parallel.h"
#include "flexvi/experiments/true_intrinsics.h"

namespace flexvi {

void RepeatableStereoOptions::Check() const {
  Require(num_subsets >= 1 && subset_size >= 3, "need at least 1 subset of at least 3 pairs");
  stereo.Check();
}

namespace {

std::vector<ViewObservations> Side(const std::vector<StereoPairObservations>& pairs, const std::vector<int>& idx,
                                   bool left) {
  std::vector<ViewObservations> v;
  for (int i : idx) {
    const auto& p = pairs[i];
    v.push_back({left ? p.left_file : p.right_file, p.object_points, left ? p.left_points : p.right_points});
  }
  return v;
}

RigSample Sample(const StereoCalibrationResult& r) {
  RigSample s;
  const Eigen::Matrix3d rot = r.T_right_left.RotationMatrix();
  for (int i = 0; i < 9; ++i) {
    s.F[i] = r.F(i / 3, i % 3);
    s.R[i] = rot(i / 3, i % 3);
  }
  for (int i = 0; i < 3; ++i) s.T[i] = r.T_right_left.translation()[i];
  return s;
}

template <size_t N>
std::array<double, N> Variance(const std::vector<RigSample>& samples, std::array<double, N> RigSample::*field) {
  std::array<double, N> mean{}, var{};
  const double n = static_cast<double>(samples.size());
  for (const auto& s : samples)
    for (size_t i = 0; i < N; ++i) mean[i] += (s.*field)[i] / n;
  for (const auto& s : samples)
    for (size_t i = 0; i < N; ++i) var[i] += ((s.*field)[i] - mean[i]) * ((s.*field)[i] - mean[i]) / std::max(1.0, n - 1);
  return var;
}

}  // namespace

RepeatableStereoResult CalibrateStereoRepeatable(const std::vector<StereoPairObservations>& pairs, int w, int h,
                                                 const RepeatableStereoOptions& o) {
  o.Check();
  Require(static_cast<int>(pairs.size()) >= o.subset_size,
          "only " + std::to_string(pairs.size()) + " pairs show the target in both images; subsets of " +
              std::to_string(o.subset_size) + " need at least that many");
  const auto subsets = DrawDistinctSubsets(static_cast<int>(pairs.size()), o.subset_size, o.num_subsets, o.seed);
  MonoCalibrationOptions mono = o.stereo.mono;
  mono.threads = 1;
  mono.compute_std_dev = false;  // only the subsets' RMS and cameras are used
  std::vector<double> rms(subsets.size(), std::numeric_limits<double>::infinity());
  std::vector<Camera> lefts(subsets.size());  // kept, so the chosen one is not solved again
  ParallelFor(subsets.size(), o.threads > 0 ? o.threads : DefaultThreadCount(), [&](size_t i) {
    try {
      const MonoCalibrationResult c = CalibrateCamera(Side(pairs, subsets[i], true), w, h, mono);
      rms[i] = c.rms_px;
      lefts[i] = c.camera;
    } catch (const Error&) {
      // A degenerate subset: never the best.
    }
  });
  const size_t best = std::min_element(rms.begin(), rms.end()) - rms.begin();
  Require(std::isfinite(rms[best]), "no subset of " + std::to_string(o.subset_size) + " pairs could be calibrated");
  RepeatableStereoResult r;
  r.subset = subsets[best];
  r.left_rms_px = rms[best];
  const Camera right = CalibrateCamera(Side(pairs, r.subset, false), w, h, mono).camera;
  std::vector<StereoPairObservations> chosen;
  for (int i : r.subset) chosen.push_back(pairs[i]);
  StereoCalibrationOptions so = o.stereo;
  so.fix_intrinsics = true;
  r.stereo = CalibrateStereo(chosen, lefts[best], right, so);
  return r;
}

StereoRepeatabilityResult StereoRepeatabilityExperiment(const std::vector<StereoPairObservations>& pairs, int w,
                                                        int h, int runs, const RepeatableStereoOptions& o) {
  Require(runs >= 2, "the experiment needs at least 2 runs");
  StereoRepeatabilityResult r;
  for (int k = 0; k < runs; ++k) {
    RepeatableStereoOptions ok = o;
    ok.seed = o.seed + k;
    r.repeatable.push_back(Sample(CalibrateStereoRepeatable(pairs, w, h, ok).stereo));
    // Plain: one random subset of the same size, both cameras and the rig solved jointly.
    const auto subset = DrawDistinctSubsets(static_cast<int>(pairs.size()), o.subset_size, 1, ok.seed + 1000003)[0];
    std::vector<StereoPairObservations> chosen;
    for (int i : subset) chosen.push_back(pairs[i]);
    MonoCalibrationOptions mono = o.stereo.mono;
    mono.threads = 1;
    mono.compute_std_dev = false;  // starting cameras
    const Camera left = CalibrateCamera(Side(pairs, subset, true), w, h, mono).camera;
    const Camera right = CalibrateCamera(Side(pairs, subset, false), w, h, mono).camera;
    StereoCalibrationOptions so = o.stereo;
    so.fix_intrinsics = false;
    so.mono.compute_std_dev = false;  // the runs' spread is the measure here
    r.plain.push_back(Sample(CalibrateStereo(chosen, left, right, so)));
  }
  r.F_variance_repeatable = Variance(r.repeatable, &RigSample::F);
  r.F_variance_plain = Variance(r.plain, &RigSample::F);
  r.R_variance_repeatable = Variance(r.repeatable, &RigSample::R);
  r.R_variance_plain = Variance(r.plain, &RigSample::R);
  r.T_variance_repeatable = Variance(r.repeatable, &RigSample::T);
  r.T_variance_plain = Variance(r.plain, &RigSample::T);
  return r;
}

}  // namespace flexvi
