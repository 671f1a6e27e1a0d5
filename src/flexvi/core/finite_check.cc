#include "flexvi/core/finite_check.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <string_view>

#include <nlohmann/json.hpp>

#include "flexvi/core/error.h"

namespace flexvi {

namespace {

bool IsNonFiniteToken(std::string token) {
  std::transform(token.begin(), token.end(), token.begin(), [](unsigned char c) { return std::tolower(c); });
  if (!token.empty() && (token[0] == '-' || token[0] == '+')) token.erase(0, 1);
  if (!token.empty() && token[0] == '.') token.erase(0, 1);
  return token == "nan" || token == "inf" || token == "infinity" || token == "nan(ind)" ||
         token.rfind("nan(", 0) == 0;
}

bool IsSeparator(char c) {
  return std::isspace(static_cast<unsigned char>(c)) || c == ',' || c == '[' || c == ']' || c == '{' ||
         c == '}' || c == ':' || c == ';';
}

void RequireFiniteJson(const nlohmann::json& j, const std::string& where) {
  if (j.is_number_float()) {
    Require(std::isfinite(j.get<double>()),
            "internal error: the result would hold a non-finite number at " + (where.empty() ? "/" : where) +
                "; nothing was written (please report this with the input)");
  } else if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) RequireFiniteJson(it.value(), where + "/" + it.key());
  } else if (j.is_array()) {
    for (size_t k = 0; k < j.size(); ++k) RequireFiniteJson(j[k], where + "/" + std::to_string(k));
  }
}

}  // namespace

std::string FiniteJsonText(const nlohmann::json& j, int indent) {
  RequireFiniteJson(j, "");
  try {
    return j.dump(indent);
  } catch (const nlohmann::json::exception&) {  // text that is not UTF-8
    throw Error("the result holds text that is not valid UTF-8 (a file name?): rename the inputs; nothing was written");
  }
}

bool IsCheckedTextOutput(const std::string& path, const std::string& contents) {
  for (std::string_view page : {"<!DOCTYPE html", "<html", "<svg", "<?xml"})
    if (contents.compare(0, page.size(), page) == 0) return false;
  const auto ends_with = [&](std::string_view s) {
    return path.size() >= s.size() && path.compare(path.size() - s.size(), s.size(), s) == 0;
  };
  return ends_with(".yaml") || ends_with(".yml") || ends_with(".json") || ends_with(".csv") ||
         ends_with(".txt");
}

void RequireNoNonFiniteNumbers(const std::string& path, const std::string& text) {
  int line = 1;
  size_t i = 0;
  const size_t n = text.size();
  while (i < n) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      ++i;
    } else if (c == '"' || c == '\'') {  // a quoted string: skip it (escapes included)
      ++i;
      while (i < n && text[i] != c) {
        if (text[i] == '\\' && c == '"') ++i;
        if (i < n && text[i] == '\n') ++line;
        ++i;
      }
      ++i;
    } else if (c == '#' && (i == 0 || IsSeparator(text[i - 1]))) {  // a YAML comment
      while (i < n && text[i] != '\n') ++i;
    } else if (IsSeparator(c)) {
      ++i;
    } else {
      const size_t start = i;
      while (i < n && !IsSeparator(text[i]) && text[i] != '"' && text[i] != '\'') ++i;
      // A token directly followed by ':' is a key (a YAML key named "inf" is a name).
      const bool is_key = i < n && text[i] == ':';
      if (!is_key && IsNonFiniteToken(text.substr(start, i - start)))
        throw Error("internal error: the result for '" + path + "' would hold a non-finite number (" +
                    text.substr(start, std::min<size_t>(i - start, 12)) + ") on line " + std::to_string(line) +
                    "; nothing was written (please report this with the input)");
    }
  }
}

}  // namespace flexvi
