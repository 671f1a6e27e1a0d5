// Python's side of an operation's options (src/flexvi/ops/option_spec.h): the keyword
// arguments of a function are its Request's fields, read through the one table
// (ops::OptionsFromJson: the command line's names with '_', its ranges and choices), and the
// function's signature line (which flexvi/_arguments.py checks each call against) is printed
// from the same table. Included by flexvi_module.cc only (pybind11 and nlohmann are heavy).
#pragma once

#include <cmath>
#include <optional>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>
#include <pybind11/pybind11.h>

#include "flexvi/core/error.h"
#include "flexvi/ops/detection.h"
#include "flexvi/ops/options_json.h"

namespace flexvi::python {

namespace py = pybind11;

// A Python value as JSON: None, bool, int, float, str, and lists / tuples / dicts of them
// (numpy scalars and arrays through their tolist()). Anything else is a TypeError naming
// the argument `name`.
inline nlohmann::json JsonOf(const py::handle& h, const std::string& name) {
  if (h.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(h)) return h.cast<bool>();
  if (py::isinstance<py::int_>(h) || (py::hasattr(h, "__index__") && !py::isinstance<py::float_>(h))) {
    const py::int_ i = py::reinterpret_steal<py::int_>(PyNumber_Index(h.ptr()));
    if (!i) throw py::error_already_set();
    if (py::int_(0) <= i) {
      const unsigned long long u = PyLong_AsUnsignedLongLong(i.ptr());
      if (PyErr_Occurred()) {
        PyErr_Clear();
        throw Error("argument '" + name + "' is too large: at most " + std::to_string(UINT64_MAX));
      }
      return static_cast<uint64_t>(u);
    }
    const long long v = PyLong_AsLongLong(i.ptr());
    if (PyErr_Occurred()) {
      PyErr_Clear();
      throw Error("argument '" + name + "' is too small");
    }
    return static_cast<int64_t>(v);
  }
  if (py::isinstance<py::float_>(h) || py::hasattr(h, "__float__")) return h.cast<double>();
  if (py::isinstance<py::str>(h)) return h.cast<std::string>();
  if (py::isinstance<py::dict>(h)) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& [k, v] : h.cast<py::dict>()) {
      const std::string key = py::str(k);
      out[key] = JsonOf(v, name + "[" + key + "]");
    }
    return out;
  }
  if (py::hasattr(h, "tolist") && !py::isinstance<py::str>(h)) return JsonOf(h.attr("tolist")(), name);
  if (py::isinstance<py::list>(h) || py::isinstance<py::tuple>(h)) {
    nlohmann::json out = nlohmann::json::array();
    size_t i = 0;
    for (const py::handle& item : h) out.push_back(JsonOf(item, name + "[" + std::to_string(i++) + "]"));
    return out;
  }
  throw py::type_error("argument '" + name + "' must be a number, bool, str or a list of them, not " +
                       std::string(Py_TYPE(h.ptr())->tp_name));
}

inline nlohmann::json JsonOf(const py::kwargs& kwargs) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [k, v] : kwargs) {
    const std::string key = py::str(k);
    out[key] = JsonOf(v, key);
  }
  return out;
}

namespace detail {

// "name: type = default" of each option, as pybind11 writes a signature (the types
// flexvi/_arguments.py checks: bool, int, float, str, list[float]; `object` for a path or
// pattern the module converts itself).
struct SignatureVisitor {
  std::set<std::string> skip;
  std::string out;

  template <class T>
  static std::string TypeName(const ops::OptionSpec& s, const T&) {
    if constexpr (std::is_same_v<T, bool>) return "bool";
    if constexpr (std::is_same_v<T, std::string>) return s.choices.empty() ? "object" : "str";
    if constexpr (std::is_integral_v<T>) return "int";
    if constexpr (std::is_floating_point_v<T>) return "float";
    if constexpr (std::is_same_v<T, std::vector<double>>) return "list[float]";
    if constexpr (std::is_same_v<T, std::vector<std::string>>) return "list[str]";
    return "object";  // optional values: None or a number, checked by the table
  }
  template <class T>
  void operator()(const ops::OptionSpec& s, T& field) {
    if (skip.count(s.name)) return;
    std::string fallback = "None";
    if constexpr (std::is_same_v<T, std::string>) {
      if (!field.empty()) fallback = py::repr(py::str(field));
    } else if constexpr (std::is_same_v<T, std::optional<double>> || std::is_same_v<T, std::optional<int>>) {
      if (field) fallback = py::repr(py::cast(*field));
    } else {
      fallback = py::repr(py::cast(field));
    }
    out += (out.empty() ? "" : ", ") + s.name + ": " + TypeName(s, field) +
           (s.required ? std::string() : " = " + fallback);
  }
  template <class R>
  void Group(R& r) {
    r.VisitOptions(*this);
  }
};

}  // namespace detail

// The keyword parameters of `Request` in a signature line ("detector: str = 'classic', ..."),
// every option of the table but those in `skip` (given positionally by the function).
template <class Request>
std::string SignatureOf(const std::set<std::string>& skip = {}) {
  Request r;
  detail::SignatureVisitor v{skip, {}};
  r.VisitOptions(v);
  return v.out;
}

// The host's detection options, which the command line has and the service sets itself:
// cache (a folder, str or os.PathLike), no_cache, threads. Read by the module.
inline const std::set<std::string> kHostDetectionOptions = {"cache", "no_cache", "threads"};

// Sets `request` from the keyword arguments through its table (ops::OptionsFromJson: the
// names, types, ranges and choices of the command line). `extra` are keywords the function
// reads itself (progress, point arrays, a pattern object, the host's detection options).
template <class Request>
void ReadKwargs(const py::kwargs& kwargs, Request* request, const std::set<std::string>& extra = {}) {
  nlohmann::json in = nlohmann::json::object();
  for (const auto& [k, v] : kwargs) {
    const std::string key = py::str(k);
    if (extra.count(key)) continue;  // the function's own: not converted
    in[key] = JsonOf(v, key);
  }
  ops::OptionsFromJson(in, request, extra);
}

}  // namespace flexvi::python
