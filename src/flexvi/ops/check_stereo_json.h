// The JSON of a stereo check: `flexvi check stereo --json` and Python's to_json().
#pragma once

#include <nlohmann/json_fwd.hpp>

#include "flexvi/ops/check_stereo.h"

namespace flexvi::ops {

nlohmann::json ToJson(const CheckStereoResult& result);

}  // namespace flexvi::ops
