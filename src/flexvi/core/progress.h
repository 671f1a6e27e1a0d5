// Progress of a long call, one type for every layer (detection, solves, experiments,
// capture, service jobs).
#pragma once

#include <cstddef>
#include <functional>
#include <string>

namespace flexvi {

// (stage, done, total), e.g. ("detecting", 40, 120). Called from worker threads (one call at
// a time per stage is not promised); may throw to abort the call (the exception reaches the
// caller; a capture stops acquisition first).
using ProgressFn = std::function<void(const std::string& stage, size_t done, size_t total)>;

}  // namespace flexvi
