#include "softlab/reports/html.h"

#include "softlab/core/io.h"

namespace softlab {
namespace {

std::string Base64(const std::string& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned n = static_cast<unsigned char>(bytes[i]) << 16 | static_cast<unsigned char>(bytes[i + 1]) << 8 |
                       static_cast<unsigned char>(bytes[i + 2]);
    for (int k = 3; k >= 0; --k) out += kAlphabet[(n >> (6 * k)) & 63];
  }
  if (i < bytes.size()) {
    unsigned n = static_cast<unsigned char>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) n |= static_cast<unsigned char>(bytes[i + 1]) << 8;
    out += kAlphabet[(n >> 18) & 63];
    out += kAlphabet[(n >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(n >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

}  // namespace

std::string HtmlEscape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

HtmlReport::HtmlReport(std::string title) : title_(std::move(title)) {}

void HtmlReport::Heading(const std::string& text, int level) {
  const std::string tag = "h" + std::to_string(level);
  body_ += "<" + tag + ">" + HtmlEscape(text) + "</" + tag + ">\n";
}

void HtmlReport::Paragraph(const std::string& text) { body_ += "<p>" + HtmlEscape(text) + "</p>\n"; }

void HtmlReport::Code(const std::string& text) { body_ += "<pre>" + HtmlEscape(text) + "</pre>\n"; }

void HtmlReport::Table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows) {
  body_ += "<table>\n<tr>";
  for (const std::string& h : header) body_ += "<th>" + HtmlEscape(h) + "</th>";
  body_ += "</tr>\n";
  for (const auto& row : rows) {
    body_ += "<tr>";
    for (const std::string& cell : row) body_ += "<td>" + HtmlEscape(cell) + "</td>";
    body_ += "</tr>\n";
  }
  body_ += "</table>\n";
}

void HtmlReport::Figure(const std::string& png_path, const std::string& caption) {
  body_ += "<figure><img alt=\"" + HtmlEscape(caption) + "\" src=\"data:image/png;base64," +
           Base64(ReadFileBytes(png_path)) + "\"><figcaption>" + HtmlEscape(caption) + "</figcaption></figure>\n";
}

void HtmlReport::Links(const std::vector<std::pair<std::string, std::string>>& links) {
  body_ += "<ul>\n";
  for (const auto& [href, text] : links) {
    body_ += "<li><a href=\"" + HtmlEscape(href) + "\">" + HtmlEscape(text) + "</a></li>\n";
  }
  body_ += "</ul>\n";
}

std::string HtmlReport::ToString() const {
  const std::string check =
      image_check_ ? "<script>window.addEventListener('load',function(){var n=document.images.length,b=0;"
                     "for(var i=0;i<n;++i){var m=document.images[i];if(!(m.complete&&m.naturalWidth>0))++b;}"
                     "document.body.setAttribute('data-images',b?'broken '+b+' of '+n:'ok '+n);});</script>\n"
                   : "";
  return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" + HtmlEscape(title_) +
         "</title>\n<style>body{font-family:sans-serif;max-width:980px;margin:2em auto;padding:0 1em}"
         "table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}"
         "th{background:#eee}pre{background:#f6f6f6;padding:6px;overflow-x:auto}img{max-width:100%}"
         "figcaption{color:#444;font-size:90%}</style>\n</head>\n<body>\n<h1>" +
         HtmlEscape(title_) + "</h1>\n" + body_ + check + "</body>\n</html>\n";
}

}  // namespace softlab
