#pragma once
// One round of k-sigma corner rejection, the rule of the mono and the stereo calibration.
#include <vector>

namespace flexvi {

struct CornerOutlierRule {
  double sigmas = 0;     // reject beyond this many sigmas (0: off)
  double floor_px = 0;   // ...and never below this residual (px)
  int min_kept = 6;      // a group (one camera's view) keeps at least this many corners
};

struct RejectedCorner {
  int group = 0;           // index into the groups given
  int point = 0;           // index into the group's corners
  double residual_px = 0;  // its residual when rejected
};

// `residual_px[g][i]` is the residual norm of corner i of group g, `active[g]` says which
// corners take part. sigma is per coordinate over the active corners of all groups,
// sqrt(sum e^2 / 2n); corners beyond max(floor_px, sigmas * sigma) are made inactive, in
// order, while their group has more than `min_kept` active. Returns the rejected.
std::vector<RejectedCorner> RejectCornerOutliers(const std::vector<std::vector<double>>& residual_px,
                                                 const std::vector<std::vector<char>*>& active,
                                                 const CornerOutlierRule& rule);

}  // namespace flexvi
