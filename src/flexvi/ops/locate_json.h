// The JSON of a located target: `flexvi locate --json` (and its -o file) and Python's
// to_json().
#pragma once

#include <nlohmann/json_fwd.hpp>

#include "flexvi/ops/locate.h"

namespace flexvi::ops {

nlohmann::json ToJson(const LocateResult& result);

}  // namespace flexvi::ops
