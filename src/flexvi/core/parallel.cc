#include "flexvi/core/parallel.h"

#include "flexvi/core/files.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace flexvi {

int DefaultThreadCount() {
  return std::max(1u, std::thread::hardware_concurrency());
}

void ParallelFor(size_t count, int threads, const std::function<void(size_t)>& fn) {
  const size_t workers = std::min(count, static_cast<size_t>(std::max(1, threads)));
  if (workers <= 1) {
    for (size_t i = 0; i < count; ++i) fn(i);
    return;
  }
  std::atomic<size_t> next{0};
  std::exception_ptr first_error;
  std::mutex error_mutex;
  // The workers read what the caller may read (the service's image roots), recorded where
  // the caller's reads are.
  const std::vector<std::string>* roots = CurrentReadRoots();
  const std::vector<std::string>* named = CurrentNamedReadRoots();
  const std::atomic<bool>* cancel = CurrentCancelFlag();
  ReadRecord* record = CurrentReadRecord();
  auto work = [&]() {
    const ScopedReadRoots scope(roots, named, cancel);
    const ScopedReadRecording recording(record);
    for (size_t i = next++; i < count; i = next++) {
      try {
        fn(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!first_error) first_error = std::current_exception();
        next = count;  // Stop handing out work.
      }
    }
  };
  std::vector<std::thread> pool;
  for (size_t t = 0; t < workers; ++t) pool.emplace_back(work);
  for (auto& t : pool) t.join();
  if (first_error) std::rethrow_exception(first_error);
}

}  // namespace flexvi
