#include "flexvi/calib/corner_outliers.h"

#include <algorithm>
#include <cmath>

#include "flexvi/core/error.h"

namespace flexvi {

std::vector<RejectedCorner> RejectCornerOutliers(const std::vector<std::vector<double>>& residual_px,
                                                 const std::vector<std::vector<char>*>& active,
                                                 const CornerOutlierRule& rule) {
  Require(residual_px.size() == active.size(), "corner rejection: one activity list per group of residuals");
  std::vector<RejectedCorner> rejected;
  if (rule.sigmas <= 0) return rejected;
  double sum_sq = 0;
  int count = 0;
  for (size_t g = 0; g < residual_px.size(); ++g) {
    Require(residual_px[g].size() == active[g]->size(), "corner rejection: one activity flag per residual");
    for (size_t i = 0; i < residual_px[g].size(); ++i)
      if ((*active[g])[i]) {
        sum_sq += residual_px[g][i] * residual_px[g][i];
        ++count;
      }
  }
  if (count == 0) return rejected;
  const double limit = std::max(rule.floor_px, rule.sigmas * std::sqrt(sum_sq / (2.0 * count)));
  for (size_t g = 0; g < residual_px.size(); ++g) {
    std::vector<char>& a = *active[g];
    int kept = static_cast<int>(std::count(a.begin(), a.end(), 1));
    for (size_t i = 0; i < residual_px[g].size(); ++i)
      if (a[i] && residual_px[g][i] > limit && kept > rule.min_kept) {
        a[i] = 0;
        --kept;
        rejected.push_back({static_cast<int>(g), static_cast<int>(i), residual_px[g][i]});
      }
  }
  return rejected;
}

}  // namespace flexvi
