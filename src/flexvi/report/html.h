// A self-contained HTML document: one file, styles inline, figures inline as SVG, no
// network and no JavaScript. Every text that reaches it is escaped (HtmlEscape), so that
// a file name or a label from an input file cannot add markup.
#pragma once

#include <string>
#include <vector>

namespace flexvi {

// `text` with & < > " ' replaced by entities, and control characters (except tab and
// newline) and invalid UTF-8 bytes by U+FFFD.
std::string HtmlEscape(const std::string& text);

class HtmlDocument {
 public:
  explicit HtmlDocument(const std::string& title);
  // A section with the element id `id` ([a-z0-9-]) and a heading; later content goes into it.
  void Section(const std::string& id, const std::string& heading);
  void Paragraph(const std::string& text);              // escaped
  void Note(const std::string& text);                   // escaped, shown as a remark
  void Warning(const std::string& text);                // escaped, shown as a warning
  // A table: header cells and rows of cells, escaped; rows in `marked` are highlighted.
  void Table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
             const std::vector<bool>& marked = {});
  // Markup that the caller made safe (figures from Plotter, or markup built of escaped text).
  void Raw(const std::string& html);
  std::string Str() const;

 private:
  std::string title_;
  std::string body_;
  std::vector<std::pair<std::string, std::string>> toc_;  // (id, heading)
  bool in_section_ = false;
};

// printf-style formatting of one number ("%.4f"); "-" for a value that is not finite (an overflow of a hostile
// result's numbers), never inf or nan.
std::string Fmt(const char* format, double value);

}  // namespace flexvi
