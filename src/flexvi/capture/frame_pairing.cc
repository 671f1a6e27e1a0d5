#include "flexvi/capture/frame_pairing.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "flexvi/core/error.h"

namespace flexvi {

namespace {

// Index of the element of the sorted `times` nearest to t (-1 for an empty list).
int Nearest(const std::vector<int64_t>& times, int64_t t) {
  if (times.empty()) return -1;
  const auto it = std::lower_bound(times.begin(), times.end(), t);
  int best = static_cast<int>(it - times.begin());
  if (best == static_cast<int>(times.size())) return best - 1;
  if (best > 0 && (t - times[best - 1]) <= (times[best] - t)) --best;
  return best;
}

std::string Ms(double ms) {
  char text[64];
  std::snprintf(text, sizeof text, "%.2f ms", ms);
  return text;
}

void RequireSorted(const std::vector<int64_t>& t, const char* side) {
  for (size_t i = 1; i < t.size(); ++i)
    Require(t[i] >= t[i - 1], std::string("the ") + side + " camera's timestamps go backwards at frame " +
                                  std::to_string(i) + ": its clock was reset during the capture (capture again)");
}

}  // namespace

TimestampPairing PairByTimestamp(const std::vector<int64_t>& left_ns, const std::vector<int64_t>& right_ns,
                                 double max_pair_dt_ms) {
  Require(std::isfinite(max_pair_dt_ms) && max_pair_dt_ms > 0,
          "max_pair_dt must be a positive number of milliseconds");
  RequireSorted(left_ns, "left");
  RequireSorted(right_ns, "right");
  TimestampPairing out;
  // First pass: mutual nearest frames. Later passes: the frames left over, paired again
  // among themselves (an exposure so late that its nearest frame is the next trigger's is
  // still its own trigger's partner, and too far apart), until a pass pairs none.
  std::vector<int> left_partner(left_ns.size(), -1), right_partner(right_ns.size(), -1);
  for (bool paired = true; paired;) {
    paired = false;
    std::vector<int> li, ri;  // candidates of this pass
    std::vector<int64_t> lt, rt;
    for (size_t i = 0; i < left_ns.size(); ++i)
      if (left_partner[i] < 0) li.push_back(static_cast<int>(i)), lt.push_back(left_ns[i]);
    for (size_t j = 0; j < right_ns.size(); ++j)
      if (right_partner[j] < 0) ri.push_back(static_cast<int>(j)), rt.push_back(right_ns[j]);
    for (size_t a = 0; a < lt.size(); ++a) {
      const int b = Nearest(rt, lt[a]);
      if (b >= 0 && Nearest(lt, rt[b]) == static_cast<int>(a)) {
        left_partner[li[a]] = ri[b];
        right_partner[ri[b]] = li[a];
        paired = true;
      }
    }
  }
  for (size_t i = 0; i < left_ns.size(); ++i) {
    const int j = left_partner[i];
    if (j < 0) {
      UnpairedFrame u;
      u.left = static_cast<int>(i);
      u.reason = right_ns.empty() ? "the right camera delivered no frame"
                                  : "no right frame near it in time (the right camera lost this frame)";
      out.dropped.push_back(u);
      continue;
    }
    const double dt_ms = static_cast<double>(left_ns[i] - right_ns[j]) * 1e-6;
    if (std::abs(dt_ms) > max_pair_dt_ms) {
      out.dropped.push_back({static_cast<int>(i), j, dt_ms,
                             "dt " + Ms(std::abs(dt_ms)) + " exceeds max_pair_dt " + Ms(max_pair_dt_ms) +
                                 ": the two exposures were not simultaneous"});
      continue;
    }
    out.pairs.push_back({static_cast<int>(i), j, dt_ms});
  }
  for (size_t j = 0; j < right_ns.size(); ++j)
    if (right_partner[j] < 0) {
      UnpairedFrame u;
      u.right = static_cast<int>(j);
      u.reason = left_ns.empty() ? "the left camera delivered no frame"
                                 : "no left frame near it in time (the left camera lost this frame)";
      out.dropped.push_back(u);
    }
  return out;
}

}  // namespace flexvi
