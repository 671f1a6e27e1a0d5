#include "flexvi/ops/check_stereo_json.h"

#include <nlohmann/json.hpp>

namespace flexvi::ops {

nlohmann::json ToJson(const CheckStereoResult& r) {
  const DistanceCheck& c = r.check;
  nlohmann::json pairs = nlohmann::json::array();
  for (const auto& p : c.pairs)
    pairs.push_back(
        {{"left", p.left_file},
         {"right", p.right_file},
         {"mean_error", p.mean_error},
         {"mean_abs_error", p.mean_abs_error},
         {"max_abs_error", p.max_abs_error},
         {"rigid_rms_px", p.rigid_rms_px},
         {"cameras_disagree_along_baseline", p.cameras_disagree_along_baseline},
         {"predicted_bias", p.predicted_bias}});
  return {{"pairs_checked", c.pairs_checked},
          {"pairs", pairs},
          {"pairs_skipped", c.pairs_skipped},
          {"distances", c.distances},
          {"nominal", r.nominal},
          {"unit", r.unit},
          {"error_definition",
           "(p_b - p_a) . R n / |n| - |n|: triangulated neighbour vector along the "
           "board's direction n (rotation R "
           "of the pair's rigid board pose) minus the nominal length"},
          {"mean_error", c.mean_error},
          {"std_error", c.std_error},
          {"mean_abs_error", c.mean_abs_error},
          {"max_abs_error", c.max_abs_error}};
}

}  // namespace flexvi::ops
