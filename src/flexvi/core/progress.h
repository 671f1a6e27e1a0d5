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

// `progress` with every stage reported as `stage` (empty when `progress` is), for a caller
// that runs one callee under names of its own ("detecting left", "subset size 20").
inline ProgressFn RenamedStage(const ProgressFn& progress, const std::string& stage) {
  if (!progress) return nullptr;
  return [progress, stage](const std::string&, size_t done, size_t total) { progress(stage, done, total); };
}

}  // namespace flexvi
