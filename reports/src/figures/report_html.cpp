// report.html: the report.md of a directory as one self-contained HTML page,
// for CI artifact viewers that show HTML but not Markdown. Every image is
// embedded as a data: URI, so the page can be copied alone. Renders the
// Markdown subset report.cpp writes: headings, images, tables, block quotes,
// paragraphs, `code` and **bold**.
#include "safeprio/reports/report.hpp"

#include "data/markup.hpp"

#include <algorithm>
#include <fstream>
#include <iterator>
#include <sstream>

namespace safeprio::reports {
namespace {

std::string html_escape(const std::string& s) { return markup_escape(s); }

// `code`, **bold** and the \| escape, on escaped text.
std::string inline_html(const std::string& md) {
  std::string text = html_escape(md), out;
  bool code = false, bold = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\\' && i + 1 < text.size() && text[i + 1] == '|') {
      out += '|';
      ++i;
    } else if (text[i] == '`') {
      out += code ? "</code>" : "<code>";
      code = !code;
    } else if (!code && text.compare(i, 2, "**") == 0) {
      out += bold ? "</strong>" : "<strong>";
      bold = !bold;
      ++i;
    } else {
      out += text[i];
    }
  }
  if (code) out += "</code>";
  if (bold) out += "</strong>";
  return out;
}

std::vector<std::string> table_cells(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  for (std::size_t i = 1; i < line.size(); ++i) {  // past the leading '|'
    if (line[i] == '\\' && i + 1 < line.size() && line[i + 1] == '|') {
      cell += "\\|";
      ++i;
    } else if (line[i] == '|') {
      const auto b = cell.find_first_not_of(' '), e = cell.find_last_not_of(' ');
      cells.push_back(b == std::string::npos ? std::string() : cell.substr(b, e - b + 1));
      cell.clear();
    } else {
      cell += line[i];
    }
  }
  return cells;
}

}  // namespace

std::string base64_encode(const std::string& bytes) {
  static const char* const alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    for (int k = 18; k >= 0; k -= 6) out += alphabet[(v >> k) & 63];
  }
  if (const std::size_t rest = bytes.size() - i; rest > 0) {
    unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    if (rest == 2) v |= static_cast<unsigned char>(bytes[i + 1]) << 8;
    out += alphabet[(v >> 18) & 63];
    out += alphabet[(v >> 12) & 63];
    out += rest == 2 ? alphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string report_html(const std::string& markdown, const std::filesystem::path& dir) {
  std::istringstream in(markdown);
  std::ostringstream body;
  std::string line, title = "safeprio report";
  std::vector<std::string> table, quote, paragraph;
  const auto flush = [&] {
    if (!paragraph.empty()) {
      body << "<p>";
      for (std::size_t i = 0; i < paragraph.size(); ++i) body << (i ? " " : "") << inline_html(paragraph[i]);
      body << "</p>\n";
      paragraph.clear();
    }
    if (!quote.empty()) {
      body << "<blockquote>";
      for (const auto& q : quote) body << inline_html(q) << " ";
      body << "</blockquote>\n";
      quote.clear();
    }
    if (!table.empty()) {
      body << "<table>\n";
      for (std::size_t r = 0; r < table.size(); ++r) {
        if (r == 1) continue;  // the |---| separator
        const auto cells = table_cells(table[r]);
        // A header of empty cells (a key-value table) is left out.
        if (r == 0 && std::all_of(cells.begin(), cells.end(), [](const std::string& c) { return c.empty(); })) continue;
        body << "<tr>";
        for (const auto& cell : cells) {
          body << (r == 0 ? "<th>" : "<td>") << inline_html(cell) << (r == 0 ? "</th>" : "</td>");
        }
        body << "</tr>\n";
      }
      body << "</table>\n";
      table.clear();
    }
  };
  while (std::getline(in, line)) {
    if (line.empty()) {
      flush();
    } else if (line.rfind("# ", 0) == 0) {
      flush();
      title = line.substr(2);
      body << "<h1>" << inline_html(title) << "</h1>\n";
    } else if (line.rfind("## ", 0) == 0) {
      flush();
      body << "<h2>" << inline_html(line.substr(3)) << "</h2>\n";
    } else if (line.rfind("![", 0) == 0 && line.find("](") != std::string::npos && line.back() == ')') {
      flush();
      const auto mid = line.find("](");
      const std::string alt = line.substr(2, mid - 2), file = line.substr(mid + 2, line.size() - mid - 3);
      std::ifstream image(dir / file, std::ios::binary);
      const std::string bytes{std::istreambuf_iterator<char>(image), std::istreambuf_iterator<char>()};
      if (bytes.empty()) {
        body << "<blockquote><strong>Missing image:</strong> " << html_escape(file) << "</blockquote>\n";
      } else {
        const std::string extension = std::filesystem::path(file).extension().string();
        const char* mime = extension == ".webp" ? "image/webp" : extension == ".gif" ? "image/gif" : "image/png";
        body << "<figure><img alt=\"" << html_escape(alt) << "\" src=\"data:" << mime << ";base64,"
             << base64_encode(bytes) << "\"></figure>\n";
      }
    } else if (line.front() == '|') {
      if (!paragraph.empty() || !quote.empty()) flush();
      table.push_back(line);
    } else if (line.front() == '>') {
      if (!paragraph.empty() || !table.empty()) flush();
      if (line.size() > 2) quote.push_back(line.substr(2));
    } else {
      if (!quote.empty() || !table.empty()) flush();
      paragraph.push_back(line);
    }
  }
  flush();
  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" << html_escape(title)
       << "</title>\n<style>\n"
       << "body{font-family:sans-serif;max-width:1400px;margin:1em auto;padding:0 1em;color:#222;background:#fff}\n"
       << "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #bbb;padding:2px 8px;text-align:left}\n"
       << "th{background:#eee}figure{margin:0.5em 0}img{max-width:100%;height:auto;border:1px solid #ddd}\n"
       << "blockquote{border-left:4px solid #c60;margin:0.5em 0;padding:0.2em 0.8em;background:#fff4e8}\n"
       << "code{background:#f2f2f2;padding:0 3px}\n</style>\n</head>\n<body>\n"
       << body.str() << "</body>\n</html>\n";
  return html.str();
}

}  // namespace safeprio::reports
