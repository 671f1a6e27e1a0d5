// A numeric flag's range for CLI11, shared by the subcommands that bound their options.
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <CLI/CLI.hpp>

namespace flexvi::app {

// CLI::Range that leaves NaN and infinity to main's finite-number check (its message
// says so), and says the range in plain numbers.
inline CLI::Validator InRange(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& value) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(value.c_str(), &end);
        if (end == value.c_str() || *end != '\0' || !std::isfinite(v) || (v >= lo && v <= hi)) return "";
        char buf[96];
        std::snprintf(buf, sizeof(buf), "must be in [%g, %g], not %s", lo, hi, value.substr(0, 24).c_str());
        return buf;
      },
      "", "RANGE");
}

// A seed: a whole number in 0..2^64-1, written in digits (CLI11 took "-1" and
// "18446744073709551616" as 18446744073709551615, silently).
inline CLI::Validator SeedNumber() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        bool digits = !value.empty() && value.size() <= 20;
        for (const char c : value) digits = digits && c >= '0' && c <= '9';
        if (digits) {
          errno = 0;
          std::strtoull(value.c_str(), nullptr, 10);
          if (errno == 0) return "";
        }
        return "must be a whole number in 0..18446744073709551615, not " + value.substr(0, 24);
      },
      "", "SEED");
}

}  // namespace flexvi::app
