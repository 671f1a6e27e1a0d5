// Pairing the frames of two cameras by their timestamps: each frame with the other
// camera's frame nearest in time, when each is the other's nearest (so a frame one camera
// lost does not shift every later pair by one), then the frames left over paired the same
// way among themselves (a very late exposure); pairs farther apart than a limit are
// dropped with their reason.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace flexvi {

struct TimestampPair {
  int left = 0;       // index into the left timestamps
  int right = 0;      // index into the right timestamps
  double dt_ms = 0;   // left time minus right time, milliseconds
};

struct UnpairedFrame {
  int left = -1;      // index of the left frame, -1 when the entry is a right frame alone
  int right = -1;     // index of the right frame, -1 when the entry is a left frame alone
  double dt_ms = 0;   // left minus right when both are given (a pair too far apart)
  std::string reason;
};

struct TimestampPairing {
  std::vector<TimestampPair> pairs;      // in increasing left time
  std::vector<UnpairedFrame> dropped;    // pairs beyond the limit and frames without a partner
};

// Pairs frames stamped `left_ns` and `right_ns` (nanoseconds on one clock, each list in
// increasing order). A mutual-nearest pair with |dt| > max_pair_dt_ms is dropped
// ("dt 7.20 ms exceeds max_pair_dt 2.00 ms"); a frame whose nearest frame is another's
// partner is dropped as without a partner. Throws flexvi::Error for a limit that is not
// positive and finite, or timestamps out of order.
TimestampPairing PairByTimestamp(const std::vector<int64_t>& left_ns, const std::vector<int64_t>& right_ns,
                                 double max_pair_dt_ms);

}  // namespace flexvi
