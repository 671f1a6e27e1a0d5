// The last line of defence against NaN and inf in a result file: every output a command
// writes as text (YAML, CSV, JSON) is scanned before it is staged, and a non-finite
// number refuses the whole output set. The solvers and writers check their own numbers;
// this catches what they miss, so that no result file ever holds NaN or inf.
#pragma once

#include <string>

#include <nlohmann/json_fwd.hpp>

namespace flexvi {

// Throws flexvi::Error naming `path` and the line when `text` holds a NaN or an infinity
// as a value: a token (outside quotes and comments) such as nan, -nan, inf, -inf,
// .nan, .inf (OpenCV's YAML spelling), NaN or Infinity (any case).
void RequireNoNonFiniteNumbers(const std::string& path, const std::string& text);

// `j` as text (indent as nlohmann's dump), after checking that it holds no NaN or
// infinity: nlohmann would write either as null, which reads as "absent" when the value
// is in fact broken. Throws flexvi::Error naming the key path.
std::string FiniteJsonText(const nlohmann::json& j, int indent = 1);

// True when `path` names a text format that RequireNoNonFiniteNumbers applies to
// (.yaml, .yml, .json, .csv, .txt) and `contents` is not a page (HTML, SVG, XML),
// whatever its name: a page's text ("infinity" in a label) holds no numbers to read back.
bool IsCheckedTextOutput(const std::string& path, const std::string& contents);

}  // namespace flexvi
