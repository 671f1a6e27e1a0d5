#include "flexvi/report/html.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "flexvi/core/error.h"

namespace flexvi {

namespace {

// Length of the valid UTF-8 sequence at s[i], or 0.
size_t Utf8Length(const std::string& s, size_t i) {
  const unsigned char c = static_cast<unsigned char>(s[i]);
  size_t n = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xe ? 3 : (c >> 3) == 0x1e ? 4 : 0;
  if (n == 0 || i + n > s.size()) return 0;
  for (size_t k = 1; k < n; ++k)
    if ((static_cast<unsigned char>(s[i + k]) >> 6) != 0x2) return 0;
  if (n == 2 && c < 0xc2) return 0;  // overlong
  return n;
}

const char kStyle[] =
    "body{font-family:'DejaVu Sans',sans-serif;max-width:1100px;margin:1em auto;padding:0 1em;color:#222}"
    "h1{font-size:1.6em}h2{border-bottom:1px solid #ccc;margin-top:1.6em}"
    "table{border-collapse:collapse;margin:0.6em 0;font-size:0.9em}"
    "td,th{border:1px solid #ccc;padding:2px 8px;text-align:left}th{background:#f0f0f0}"
    "td.n{text-align:right}tr.marked td{background:#fde2e2}"
    ".note{color:#555;font-style:italic}.warning{color:#a00000}"
    "figure{margin:0.8em 0}figure svg{max-width:100%;height:auto;display:block}"
    "figcaption{font-size:0.85em;color:#444}nav ul{columns:2}";

}  // namespace

std::string HtmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size();) {
    const char c = text[i];
    const unsigned char u = static_cast<unsigned char>(c);
    if (c == '&') out += "&amp;";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '"') out += "&quot;";
    else if (c == '\'') out += "&#39;";
    else if ((u < 0x20 && c != '\n' && c != '\t') || u == 0x7f) out += "\xef\xbf\xbd";
    if (u < 0x80) {
      if (!(c == '&' || c == '<' || c == '>' || c == '"' || c == '\'' || (u < 0x20 && c != '\n' && c != '\t') ||
            u == 0x7f))
        out += c;
      ++i;
      continue;
    }
    const size_t n = Utf8Length(text, i);
    if (n == 0) {
      out += "\xef\xbf\xbd";
      ++i;
    } else {
      out.append(text, i, n);
      i += n;
    }
  }
  return out;
}

std::string Fmt(const char* format, double value) {
  if (!std::isfinite(value)) return "-";  // an overflow of a hostile result's numbers: never inf or nan
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, value);
  return buf;
}

HtmlDocument::HtmlDocument(const std::string& title) : title_(title) {}

void HtmlDocument::Section(const std::string& id, const std::string& heading) {
  Require(!id.empty() && std::all_of(id.begin(), id.end(), [](char c) {
            return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-';
          }), "internal: section id '" + id + "' is not [a-z0-9-]");
  if (in_section_) body_ += "</section>\n";
  body_ += "<section id=\"" + id + "\">\n<h2>" + HtmlEscape(heading) + "</h2>\n";
  toc_.emplace_back(id, heading);
  in_section_ = true;
}

void HtmlDocument::Paragraph(const std::string& text) { body_ += "<p>" + HtmlEscape(text) + "</p>\n"; }
void HtmlDocument::Note(const std::string& text) { body_ += "<p class=\"note\">" + HtmlEscape(text) + "</p>\n"; }
void HtmlDocument::Warning(const std::string& text) {
  body_ += "<p class=\"warning\">" + HtmlEscape(text) + "</p>\n";
}

void HtmlDocument::Table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
                         const std::vector<bool>& marked) {
  body_ += "<table>\n<tr>";
  for (const auto& h : header) body_ += "<th>" + HtmlEscape(h) + "</th>";
  body_ += "</tr>\n";
  for (size_t r = 0; r < rows.size(); ++r) {
    body_ += r < marked.size() && marked[r] ? "<tr class=\"marked\">" : "<tr>";
    for (const auto& c : rows[r]) {
      // Numbers right-aligned, so that their digits line up.
      const bool number = !c.empty() && c.find_first_not_of("0123456789.+-e ,") == std::string::npos &&
                          c.find_first_of("0123456789") != std::string::npos;
      body_ += (number ? "<td class=\"n\">" : "<td>") + HtmlEscape(c) + "</td>";
    }
    body_ += "</tr>\n";
  }
  body_ += "</table>\n";
}

void HtmlDocument::Raw(const std::string& html) { body_ += html; }

std::string HtmlDocument::Str() const {
  std::string out = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
                    HtmlEscape(title_) + "</title>\n<style>" + kStyle + "</style>\n</head>\n<body>\n<h1>" +
                    HtmlEscape(title_) + "</h1>\n<nav><ul>\n";
  for (const auto& [id, heading] : toc_) out += "<li><a href=\"#" + id + "\">" + HtmlEscape(heading) + "</a></li>\n";
  out += "</ul></nav>\n" + body_;
  if (in_section_) out += "</section>\n";
  return out + "</body>\n</html>\n";
}

}  // namespace flexvi
