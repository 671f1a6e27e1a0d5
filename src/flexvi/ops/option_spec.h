// The options of an operation, described once for every front end (docs/options.md).
//
// A Request struct lists its options in a member template
//
//   template <class Visitor> void VisitOptions(Visitor& v) {
//     v(Opt("min_corners", "an image counts with at least this many corners").Range(4, 100000),
//       min_corners);
//     ...
//   }
//
// and each front end is a visitor over that list: the command line binds `--min-corners`
// (CLI11, apps/flexvi/option_binding.h), the service and Python read `min_corners` from a
// JSON object or keyword arguments (options_json.h), docs/options.md is printed from it, and
// CheckOptions() checks every range and choice. The field's initial value is its default.
// One name per option: the JSON / Python key, and on the command line with '-' for '_'.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "flexvi/core/error.h"

namespace flexvi::ops {

struct OptionSpec {
  std::string name;   // snake_case: the JSON / Python key; --name-with-dashes on the command line
  std::string help;   // one line; the unit in it where there is one
  std::string unit;   // "px", "mm", "s", ... or "" (shown in docs and help)
  double min = -std::numeric_limits<double>::infinity();  // numbers: valid range, inclusive
  double max = std::numeric_limits<double>::infinity();
  std::vector<std::string> choices;  // strings: the valid values; empty: any string
  bool required = false;             // no default: the caller must give it
  // Only the command line has it (output files, --json), or only the library's callers
  // (a value a front end sets itself, e.g. the service's threads): see the Only* helpers.
  bool cli_only = false;
  bool hidden_from_requests = false;  // not read from JSON / Python (set by the front end)

  OptionSpec& Range(double lo, double hi) {
    min = lo;
    max = hi;
    return *this;
  }
  OptionSpec& Choices(std::vector<std::string> c) {
    choices = std::move(c);
    return *this;
  }
  OptionSpec& Unit(std::string u) {
    unit = std::move(u);
    return *this;
  }
  OptionSpec& Required() {
    required = true;
    return *this;
  }
  OptionSpec& CommandLineOnly() {
    cli_only = true;
    return *this;
  }
  OptionSpec& NotInRequests() {
    hidden_from_requests = true;
    return *this;
  }
  // The command line's spelling: --min-corners.
  std::string Flag() const {
    std::string f = "--" + name;
    for (char& c : f)
      if (c == '_') c = '-';
    return f;
  }
  bool HasRange() const { return std::isfinite(min) || std::isfinite(max); }
};

inline OptionSpec Opt(std::string name, std::string help) {
  OptionSpec s;
  s.name = std::move(name);
  s.help = std::move(help);
  return s;
}

// "between 4 and 100000", "at least 0", ...
std::string RangeText(const OptionSpec& spec);

// Throws flexvi::Error naming the option (as `key`) when `value` is outside its range.
void CheckNumber(const OptionSpec& spec, double value, const std::string& key);
// Throws flexvi::Error when `value` is not one of the spec's choices.
void CheckChoice(const OptionSpec& spec, const std::string& value, const std::string& key);

namespace detail {

struct CheckVisitor {
  void operator()(const OptionSpec&, bool&) const {}
  void operator()(const OptionSpec& s, std::string& v) const {
    if (s.required) Require(!v.empty(), "'" + s.name + "' is required: " + s.help);
    if (!v.empty()) CheckChoice(s, v, s.name);
  }
  template <class T>
  void operator()(const OptionSpec& s, T& v) const {
    if constexpr (std::is_arithmetic_v<T>) {
      CheckNumber(s, static_cast<double>(v), s.name);
    } else if constexpr (std::is_same_v<T, std::optional<double>> || std::is_same_v<T, std::optional<int>>) {
      if (v) CheckNumber(s, static_cast<double>(*v), s.name);
    } else if constexpr (std::is_same_v<T, std::vector<double>>) {
      for (double x : v) CheckNumber(s, x, s.name);
    } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
      for (const auto& x : v) CheckChoice(s, x, s.name);
    } else {
      static_assert(sizeof(T) == 0, "an option type the visitors do not know");
    }
  }
  // A group of options (a sub-request) is visited in place: its names are flat.
  template <class R>
  void Group(R& r) {
    r.VisitOptions(*this);
  }
};

}  // namespace detail

// Checks every option of `request` against its range and choices (names as the JSON keys).
template <class Request>
void CheckOptions(const Request& request) {
  Request copy = request;  // VisitOptions hands out mutable references
  detail::CheckVisitor v;
  copy.VisitOptions(v);
}

}  // namespace flexvi::ops
