// Escaping text for XML and HTML (the JUnit files, report.html) and for a
// Markdown table cell (report.md, compare.md).
#pragma once

#include <string>

namespace safeprio::reports {

/// The five XML escapes (valid in HTML too); control characters that XML 1.0
/// forbids become spaces. UTF-8 passes through.
inline std::string markup_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n' && c != '\r') out += ' ';
        else out += c;
    }
  }
  return out;
}

/// Text for a Markdown table cell: '|' escaped, line breaks as spaces.
inline std::string md_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    if (c == '|') out += "\\|";
    else if (c == '\n') out += ' ';
    else out += c;
  }
  return out;
}

}  // namespace safeprio::reports
