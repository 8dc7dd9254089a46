#include "safeprio/reports/csv.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>

namespace safeprio::reports {
namespace {

std::string trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return std::string(s.substr(b, e - b + 1));
}

std::vector<std::string> split(std::string_view line) {
  std::vector<std::string> cells;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    cells.push_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return cells;
}

bool parse_number(const std::string& cell, double& out) {
  if (cell.empty()) {
    out = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  std::string lower = cell;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  if (lower == "nan" || lower == "-nan" || lower == "null") {
    out = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  char* end = nullptr;
  errno = 0;
  out = std::strtod(cell.c_str(), &end);
  return end == cell.c_str() + cell.size();
}

}  // namespace

CsvTable CsvTable::read(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": missing or unreadable (expected a CSV file)");
  std::ostringstream text;
  text << in.rdbuf();
  return parse(text.str(), path.string());
}

CsvTable CsvTable::parse(std::string_view text, const std::string& source) {
  CsvTable t;
  t.source_ = source;
  std::size_t pos = 0, line_no = 0;
  bool have_header = false;
  while (pos <= text.size()) {
    auto nl = text.find('\n', pos);
    if (nl == std::string_view::npos) nl = text.size();
    const std::string_view line = text.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    if (trim(line).empty()) {
      if (nl >= text.size()) break;
      continue;
    }
    auto cells = split(line);
    if (!have_header) {
      t.header_ = std::move(cells);
      for (const auto& name : t.header_) {
        if (name.empty()) throw InputError(source + ":" + std::to_string(line_no) + ": empty column name in the header");
      }
      t.columns_.assign(t.header_.size(), {});
      have_header = true;
      continue;
    }
    if (cells.size() != t.header_.size()) {
      throw InputError(source + ":" + std::to_string(line_no) + ": " + std::to_string(cells.size()) +
                       " cells, expected " + std::to_string(t.header_.size()) + " (one per header column)");
    }
    for (std::size_t c = 0; c < cells.size(); ++c) {
      double v = 0.0;
      if (!parse_number(cells[c], v)) {
        throw InputError(source + ":" + std::to_string(line_no) + ": column '" + t.header_[c] + "': '" + cells[c] +
                         "' is not a number");
      }
      t.columns_[c].push_back(v);
    }
    ++t.rows_;
    if (nl >= text.size()) break;
  }
  if (!have_header) throw InputError(source + ": empty file (expected a header line and data rows)");
  return t;
}

bool CsvTable::has(const std::string& name) const {
  return std::find(header_.begin(), header_.end(), name) != header_.end();
}

const std::vector<double>& CsvTable::column(const std::string& name) const {
  const auto it = std::find(header_.begin(), header_.end(), name);
  if (it == header_.end()) throw InputError(source_ + ": no column '" + name + "'");
  return columns_[static_cast<std::size_t>(it - header_.begin())];
}

std::vector<std::string> CsvTable::names_with_prefix(const std::string& prefix) const {
  std::vector<std::string> out;
  for (const auto& h : header_) {
    if (h.rfind(prefix, 0) == 0) out.push_back(h);
  }
  return out;
}

}  // namespace safeprio::reports
