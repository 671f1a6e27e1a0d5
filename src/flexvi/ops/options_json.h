// A Request's options from and to JSON (the service's `options` object, Python's keyword
// arguments), and as the Markdown table of docs/options.md: visitors over the one list each
// Request gives in VisitOptions (option_spec.h).
#pragma once

#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "flexvi/core/text.h"
#include "flexvi/ops/option_spec.h"

namespace flexvi::ops {

namespace detail {

// Reads each option present in the object; records the names it knows.
struct JsonReadVisitor {
  const nlohmann::json& in;
  std::set<std::string> known;

  template <class T>
  void operator()(const OptionSpec& s, T& field) {
    if (s.cli_only || s.hidden_from_requests) return;
    known.insert(s.name);
    const auto it = in.find(s.name);
    if (it == in.end() || it->is_null()) return;
    Read(s, *it, &field);
  }
  template <class R>
  void Group(R& r) {
    r.VisitOptions(*this);
  }

  static void Read(const OptionSpec& s, const nlohmann::json& v, bool* out) {
    Require(v.is_boolean(), "'" + s.name + "' must be true or false");
    *out = v.get<bool>();
  }
  static void Read(const OptionSpec& s, const nlohmann::json& v, std::string* out) {
    Require(v.is_string(), "'" + s.name + "' must be a string");
    *out = v.get<std::string>();
    CheckChoice(s, *out, s.name);
  }
  static double Number(const OptionSpec& s, const nlohmann::json& v) {
    Require(v.is_number(), "'" + s.name + "' must be a number");
    const double x = v.get<double>();
    CheckNumber(s, x, s.name);
    return x;
  }
  static void Read(const OptionSpec& s, const nlohmann::json& v, double* out) { *out = Number(s, v); }
  static void Read(const OptionSpec& s, const nlohmann::json& v, std::optional<double>* out) {
    *out = Number(s, v);
  }
  template <class Int>
  static void ReadInteger(const OptionSpec& s, const nlohmann::json& v, Int* out) {
    Require(v.is_number_integer() || v.is_number_unsigned(), "'" + s.name + "' must be a whole number");
    if (v.is_number_unsigned()) {
      const auto u = v.get<uint64_t>();
      Require(u <= static_cast<uint64_t>(std::numeric_limits<Int>::max()),
              "'" + s.name + "' must be " + RangeText(s));
      *out = static_cast<Int>(u);
    } else {
      const auto i = v.get<int64_t>();
      Require(std::is_signed_v<Int> ? (i >= static_cast<int64_t>(std::numeric_limits<Int>::min()) &&
                                       i <= static_cast<int64_t>(std::numeric_limits<Int>::max()))
                                    : i >= 0,
              "'" + s.name + "' must be " + RangeText(s));
      *out = static_cast<Int>(i);
    }
    CheckNumber(s, static_cast<double>(*out), s.name);
  }
  static void Read(const OptionSpec& s, const nlohmann::json& v, int* out) { ReadInteger(s, v, out); }
  static void Read(const OptionSpec& s, const nlohmann::json& v, uint64_t* out) { ReadInteger(s, v, out); }
  static void Read(const OptionSpec& s, const nlohmann::json& v, std::optional<int>* out) {
    int x = 0;
    ReadInteger(s, v, &x);
    *out = x;
  }
  static void Read(const OptionSpec& s, const nlohmann::json& v, std::vector<double>* out) {
    Require(v.is_array(), "'" + s.name + "' must be a list of numbers");
    out->clear();
    for (const auto& x : v) out->push_back(Number(s, x));
  }
  static void Read(const OptionSpec& s, const nlohmann::json& v, std::vector<std::string>* out) {
    Require(v.is_array(), "'" + s.name + "' must be a list of strings");
    out->clear();
    for (const auto& x : v) {
      std::string text;
      Read(s, x, &text);
      out->push_back(text);
    }
  }
};

struct JsonWriteVisitor {
  nlohmann::json* out;
  template <class T>
  void operator()(const OptionSpec& s, T& field) {
    if (s.cli_only || s.hidden_from_requests) return;
    if constexpr (std::is_same_v<T, std::optional<double>> || std::is_same_v<T, std::optional<int>>) {
      if (field) (*out)[s.name] = *field;
    } else {
      (*out)[s.name] = field;
    }
  }
  template <class R>
  void Group(R& r) {
    r.VisitOptions(*this);
  }
};

struct NamesVisitor {
  std::vector<std::string> names;
  template <class T>
  void operator()(const OptionSpec& s, T&) {
    if (!s.cli_only && !s.hidden_from_requests) names.push_back(s.name);
  }
  template <class R>
  void Group(R& r) {
    r.VisitOptions(*this);
  }
};

}  // namespace detail

// The names a JSON object / Python's keywords may hold for `Request`, in table order.
template <class Request>
std::vector<std::string> OptionNames() {
  Request r;
  detail::NamesVisitor v;
  r.VisitOptions(v);
  return v.names;
}

// Sets the options `in` holds (an object; null values are left at their defaults); throws
// flexvi::Error for a key no option has (naming every valid one), a wrong type, or a value
// outside its range or choices. `allowed_extra` are keys the caller reads itself.
template <class Request>
void OptionsFromJson(const nlohmann::json& in, Request* request,
                     const std::set<std::string>& allowed_extra = {}) {
  Require(in.is_object(), "the options must be a JSON object of name: value");
  Request read = *request;  // set only when every option was read
  detail::JsonReadVisitor v{in, {}};
  read.VisitOptions(v);
  for (const auto& [key, value] : in.items()) {
    if (v.known.count(key) || allowed_extra.count(key)) continue;
    std::string valid;
    for (const auto& name : OptionNames<Request>()) valid += (valid.empty() ? "" : ", ") + name;
    for (const auto& name : allowed_extra) valid += (valid.empty() ? "" : ", ") + name;
    throw Error("unknown option " + Quote(key, 64) + ": the options are " + valid);
  }
  *request = std::move(read);
}

// Every option of `request` that requests carry, as name: value.
template <class Request>
nlohmann::json OptionsToJson(const Request& request) {
  Request copy = request;
  nlohmann::json out = nlohmann::json::object();
  detail::JsonWriteVisitor v{&out};
  copy.VisitOptions(v);
  return out;
}

namespace detail {

std::string DefaultText(const bool& v);
std::string DefaultText(const std::string& v);
std::string DefaultText(const double& v);
std::string DefaultText(const int& v);
std::string DefaultText(const uint64_t& v);
std::string DefaultText(const std::optional<double>& v);
std::string DefaultText(const std::optional<int>& v);
std::string DefaultText(const std::vector<double>& v);
std::string DefaultText(const std::vector<std::string>& v);

struct MarkdownVisitor {
  std::ostringstream* out;
  template <class T>
  void operator()(const OptionSpec& s, T& field) {
    *out << "| `" << s.name << "` | `" << s.Flag() << "` | " << (s.required ? "required" : DefaultText(field))
         << " | " << (s.unit.empty() ? "" : s.unit) << " | ";
    if (!s.choices.empty()) {
      for (size_t i = 0; i < s.choices.size(); ++i) *out << (i ? ", " : "") << "`" << s.choices[i] << "`";
    } else if (s.HasRange()) {
      *out << RangeText(s);
    }
    *out << " | " << s.help << (s.cli_only ? " (command line only)" : "")
         << (s.hidden_from_requests ? " (set by the front end)" : "") << " |\n";
  }
  template <class R>
  void Group(R& r) {
    r.VisitOptions(*this);
  }
};

}  // namespace detail

// The Markdown table of `Request`'s options (docs/options.md): name, flag, default, unit,
// valid values, help.
template <class Request>
std::string OptionsMarkdown() {
  std::ostringstream out;
  out << "| option | command line | default | unit | valid | what it does |\n|---|---|---|---|---|---|\n";
  Request r;
  detail::MarkdownVisitor v{&out};
  r.VisitOptions(v);
  return out.str();
}

}  // namespace flexvi::ops
