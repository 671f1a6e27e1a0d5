#include "flexvi/calib/stereo_stages.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "flexvi/calib/stereo_geometry.h"
#include "flexvi/calib/target_pose.h"
#include "flexvi/core/error.h"

namespace flexvi::stereo_stages {

PairRigs RigsFromEachCamera(const std::vector<StereoPairObservations>& pairs, const Camera& left,
                            const Camera& right) {
  PairRigs r;
  for (const auto& p : pairs) {
    Require(p.left_points.size() == p.object_points.size() && p.right_points.size() == p.object_points.size(),
            "pair '" + p.left_file + "' has mismatched point lists");
    r.T_left_target.push_back(SolveTargetPose(left, p.object_points, p.left_points));
    r.T_right_target.push_back(SolveTargetPose(right, p.object_points, p.right_points));
    r.T_right_left.push_back(r.T_right_target.back() * r.T_left_target.back().Inverse());
  }
  return r;
}

Rigid3 MedoidRig(const std::vector<Rigid3>& rigs) {
  Require(!rigs.empty(), "no pair to take a starting rig from");
  const size_t n = rigs.size();
  double scale = 0;
  for (const auto& r : rigs) scale += r.translation().norm() / n;  // baseline: rad -> unit
  size_t best = 0;
  double best_cost = 1e300;
  for (size_t i = 0; i < n; ++i) {
    std::vector<double> d;
    for (size_t j = 0; j < n; ++j)
      d.push_back(TranslationDistance(rigs[i], rigs[j]) + scale * RotationAngleBetween(rigs[i], rigs[j]));
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    if (d[d.size() / 2] < best_cost) {
      best_cost = d[d.size() / 2];
      best = i;
    }
  }
  return rigs[best];
}

std::vector<int> RenumberReversedRightViews(const Camera& left, const Camera& right, const Rigid3& T_right_left,
                                            std::vector<StereoPairObservations>* pairs, PairRigs* rigs) {
  std::vector<int> renumbered;
  for (size_t v = 0; v < pairs->size(); ++v) {
    StereoPairObservations& p = (*pairs)[v];
    if (!RightNumberingReversed(left, right, T_right_left, p)) continue;
    std::reverse(p.right_points.begin(), p.right_points.end());
    rigs->T_right_target[v] = SolveTargetPose(right, p.object_points, p.right_points);
    rigs->T_right_left[v] = rigs->T_right_target[v] * rigs->T_left_target[v].Inverse();
    renumbered.push_back(static_cast<int>(v));
  }
  return renumbered;
}

double MedianOwnViewRms(const std::vector<StereoPairObservations>& pairs, const Camera& left, const Camera& right,
                        const PairRigs& rigs) {
  std::vector<double> rms;
  for (size_t v = 0; v < pairs.size(); ++v) {
    const auto& p = pairs[v];
    double sq = 0;
    for (size_t i = 0; i < p.object_points.size(); ++i) {
      sq += (left.Project(rigs.T_left_target[v] * p.object_points[i]) - p.left_points[i]).squaredNorm();
      sq += (right.Project(rigs.T_right_target[v] * p.object_points[i]) - p.right_points[i]).squaredNorm();
    }
    if (!p.object_points.empty() && std::isfinite(sq)) rms.push_back(std::sqrt(sq / (2.0 * p.object_points.size())));
  }
  if (rms.empty()) return 0;
  std::nth_element(rms.begin(), rms.begin() + rms.size() / 2, rms.end());
  return rms[rms.size() / 2];
}

std::vector<int> GateSimultaneousPairs(const std::vector<double>& rigid_rms_px, double view_noise_px,
                                       const StereoCalibrationOptions& o, std::vector<StereoPairReport>* reports) {
  const size_t n = rigid_rms_px.size();
  Require(n > 0 && reports->size() == n, "the gate needs one pair report per pair error");
  std::vector<double> sorted = rigid_rms_px;
  std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.end());
  double relative = o.gate_factor * sorted[n / 2];
  if (view_noise_px > 0) relative = std::min(relative, o.max_gate_view_factor * view_noise_px);
  const double limit = std::max(o.min_gate_px, relative);
  std::vector<int> used;
  for (size_t v = 0; v < n; ++v) {
    StereoPairReport& rep = (*reports)[v];
    rep.used = !o.reject_inconsistent_pairs || rigid_rms_px[v] <= limit;
    rep.reason.clear();
    if (rep.used) {
      used.push_back(static_cast<int>(v));
      continue;
    }
    char buf[200];
    std::snprintf(buf, sizeof(buf),
                  "one board pose fits both views with RMS %.2f px, above the gate %.2f px "
                  "(epipolar RMS %.2f px): not simultaneous",
                  rigid_rms_px[v], limit, rep.epipolar_rms_px);
    rep.reason = buf;
  }
  return used;
}

PairNeighbours NeighboursOfEachPair(const std::vector<StereoPairObservations>& pairs) {
  PairNeighbours out;
  out.spacing = 1e300;
  for (const auto& p : pairs) out.spacing = std::min(out.spacing, SmallestPointDistance(p.object_points));
  for (const auto& p : pairs) out.per_pair.push_back(TargetNeighbourPairs(p.object_points, out.spacing));
  return out;
}

}  // namespace flexvi::stereo_stages
