// The one exception type of flexvi. Its message is a single line that says what is
// wrong and what the user can do about it; the CLI prints it and exits with code 2.
#pragma once

#include <stdexcept>
#include <string>

namespace flexvi {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// Throws flexvi::Error(message) when `condition` is false.
inline void Require(bool condition, const std::string& message) {
  if (!condition) throw Error(message);
}

}  // namespace flexvi
