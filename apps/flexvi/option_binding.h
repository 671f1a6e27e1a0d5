// The command line's side of an operation's options (src/flexvi/ops/option_spec.h): each
// option of a Request becomes a CLI11 flag bound to the Request's field, with its help,
// default and valid range from the one table.
#pragma once

#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include <CLI/CLI.hpp>

#include "flexvi/ops/option_spec.h"
#include "range_validator.h"

namespace flexvi::app {

struct CliBindVisitor {
  CLI::App* cmd;

  static std::string Help(const ops::OptionSpec& s) {
    std::string help = s.help;
    if (!s.unit.empty() && help.find(s.unit) == std::string::npos) help += " (" + s.unit + ")";
    return help;
  }
  static CLI::Option* Checked(const ops::OptionSpec& s, CLI::Option* o) {
    if (!s.choices.empty()) o->check(CLI::IsMember(s.choices));
    if (s.HasRange()) o->check(CLI::Range(s.min, s.max));
    if (s.required) o->required();
    return o;
  }

  void operator()(const ops::OptionSpec& s, bool& field) { cmd->add_flag(s.Flag(), field, Help(s)); }
  void operator()(const ops::OptionSpec& s, std::optional<double>& field) {
    Checked(s, cmd->add_option_function<double>(s.Flag(), [&field](const double& x) { field = x; }, Help(s)));
  }
  void operator()(const ops::OptionSpec& s, std::optional<int>& field) {
    Checked(s, cmd->add_option_function<int>(s.Flag(), [&field](const int& x) { field = x; }, Help(s)));
  }
  template <class T>
  void operator()(const ops::OptionSpec& s, std::vector<T>& field) {
    Checked(s, cmd->add_option(s.Flag(), field, Help(s) + " (comma-separated)")->delimiter(','));
  }
  template <class T>
  void operator()(const ops::OptionSpec& s, T& field) {
    auto* o = cmd->add_option(s.Flag(), field, Help(s));
    // CLI11 takes "-1" for an unsigned option as its largest value, silently.
    if constexpr (std::is_same_v<T, uint64_t>) o->check(SeedNumber());
    if constexpr (std::is_same_v<T, std::string>) {
      if (!field.empty()) o->capture_default_str();
    } else {
      o->capture_default_str();
    }
    Checked(s, o);
  }
  template <class R>
  void Group(R& r) {
    r.VisitOptions(*this);
  }
};

// Adds a flag for every option of `request` to `cmd`, bound to the request's fields (which
// must outlive the parse: hold the request in the command's shared arguments).
template <class Request>
void BindOptions(CLI::App* cmd, Request* request) {
  CliBindVisitor v{cmd};
  request->VisitOptions(v);
}

}  // namespace flexvi::app
