#pragma once
// Self-contained HTML reports (no network, no external scripts): headings, text,
// tables, code, and PNG figures embedded as data URIs, so the one file opens
// anywhere. Used by `softlab validate` and the demo's index.

#include <string>
#include <utility>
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
  /// Links to files, relative to the report: (href, text) pairs, one list.
  void Links(const std::vector<std::pair<std::string, std::string>>& links);
  /// Adds a self-check run when the page loads: the body gets
  /// data-images="ok N" if all N images decoded, else "broken K of N", for
  /// tests that open the report in a browser. The only script a report has.
  void EnableImageCheck() { image_check_ = true; }
  /// Appends the body of another report.
  void Append(const HtmlReport& other) { body_ += other.body_; }
  std::string ToString() const;

 private:
  std::string title_;
  std::string body_;
  bool image_check_{false};
};

/// HTML-escapes &, <, >, ".
std::string HtmlEscape(const std::string& text);

}  // namespace softlab
