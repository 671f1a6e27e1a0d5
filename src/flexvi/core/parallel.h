// A minimal parallel-for over the machine's cores (std::thread), for independent
// work items such as detecting a target in many images.
#pragma once

#include <cstddef>
#include <functional>

namespace flexvi {

// Number of worker threads to use by default: the hardware concurrency (at least 1).
int DefaultThreadCount();

// Calls fn(i) for every i in [0, count) on up to `threads` threads. An exception thrown
// by fn is rethrown in the caller (the first one) after all workers stopped.
void ParallelFor(size_t count, int threads, const std::function<void(size_t)>& fn);

}  // namespace flexvi
