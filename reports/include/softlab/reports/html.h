#pragma once
// Self-contained HTML reports (no network, no scripts): headings, text,
// tables, code, and PNG figures embedded as data URIs, so the one file opens
// anywhere. Used by `softlab validate` and the demo's index.

#include <string>
#include <vector>

namespace softlab {

class HtmlReport {
 public:
  explicit HtmlReport(std::string title);

  void Heading(const std::string& text, int level = 2);
  void Paragraph(const std::string& text);                 // escaped
  void Code(const std::string& text);                      // a command, preformatted
  void Table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows);
  /// Embeds the PNG at `path` (read now) with a caption; InputError if unreadable.
  void Figure(const std::string& png_path, const std::string& caption);
  /// Appends the body of another report.
  void Append(const HtmlReport& other) { body_ += other.body_; }
  std::string ToString() const;

 private:
  std::string title_;
  std::string body_;
};

/// HTML-escapes &, <, >, ".
std::string HtmlEscape(const std::string& text);

}  // namespace softlab
