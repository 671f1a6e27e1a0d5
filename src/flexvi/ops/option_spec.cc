#include "flexvi/ops/option_spec.h"

#include <cstdio>

#include "flexvi/core/text.h"
#include "flexvi/ops/options_json.h"

namespace flexvi::ops {

namespace {

std::string Number(double x) {
  char text[64];
  std::snprintf(text, sizeof text, "%.10g", x);
  return text;
}

}  // namespace

std::string RangeText(const OptionSpec& spec) {
  const std::string unit = spec.unit.empty() ? "" : " " + spec.unit;
  if (std::isfinite(spec.min) && std::isfinite(spec.max))
    return "between " + Number(spec.min) + " and " + Number(spec.max) + unit;
  if (std::isfinite(spec.min)) return "at least " + Number(spec.min) + unit;
  if (std::isfinite(spec.max)) return "at most " + Number(spec.max) + unit;
  return "a finite number";
}

void CheckNumber(const OptionSpec& spec, double value, const std::string& key) {
  Require(std::isfinite(value) && value >= spec.min && value <= spec.max,
          "'" + key + "' must be " + RangeText(spec) + " (" + spec.help + ")");
}

void CheckChoice(const OptionSpec& spec, const std::string& value, const std::string& key) {
  if (spec.choices.empty()) return;
  for (const auto& c : spec.choices)
    if (c == value) return;
  std::string valid;
  for (const auto& c : spec.choices) valid += (valid.empty() ? "" : ", ") + c;
  throw Error("'" + key + "' must be one of " + valid + ", not " + Quote(value, 64));
}

namespace detail {

std::string DefaultText(const bool& v) { return v ? "true" : "false"; }
std::string DefaultText(const std::string& v) { return v.empty() ? "" : "`" + v + "`"; }
std::string DefaultText(const double& v) { return Number(v); }
std::string DefaultText(const int& v) { return std::to_string(v); }
std::string DefaultText(const uint64_t& v) { return std::to_string(v); }
std::string DefaultText(const std::optional<double>& v) { return v ? Number(*v) : "unset"; }
std::string DefaultText(const std::optional<int>& v) { return v ? std::to_string(*v) : "unset"; }
std::string DefaultText(const std::vector<double>& v) {
  std::string out;
  for (double x : v) out += (out.empty() ? "" : ",") + Number(x);
  return out.empty() ? "none" : out;
}
std::string DefaultText(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& x : v) out += (out.empty() ? "" : ",") + x;
  return out.empty() ? "none" : out;
}

}  // namespace detail

}  // namespace flexvi::ops
