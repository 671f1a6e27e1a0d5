// Sparse files for tests of bounded reading (tests only; header only).
#pragma once

#include <fcntl.h>
#include <unistd.h>

#include <cstdint>
#include <string>

namespace flexvi::testing {

// A file of `size` bytes holding nothing but `last_byte` one byte before its end (a hole
// elsewhere: it takes no disk). False when it cannot be made.
inline bool WriteSparseFile(const std::string& path, int64_t size, char last_byte) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  if (fd < 0) return false;
  const bool ok = ::ftruncate(fd, static_cast<off_t>(size)) == 0 &&
                  ::pwrite(fd, &last_byte, 1, static_cast<off_t>(size) - 2) == 1;
  ::close(fd);
  return ok;
}

}  // namespace flexvi::testing
