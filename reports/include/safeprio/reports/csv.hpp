// Numeric CSV tables (log.csv, best_rollout.csv): a header line of column
// names, then one number per cell; "nan", "inf" and empty cells read as NaN/inf.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace safeprio::reports {

/// Bad or missing input file; the message names the file and what was expected.
class InputError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

class CsvTable {
 public:
  /// Throws InputError naming the file (and line/column) when it is missing,
  /// empty, has no data rows' worth of header, a ragged row or a non-number.
  static CsvTable read(const std::filesystem::path& path);
  /// `source` names the text in error messages.
  static CsvTable parse(std::string_view text, const std::string& source);

  const std::vector<std::string>& header() const { return header_; }
  std::size_t rows() const { return rows_; }
  bool has(const std::string& name) const;
  /// Column by name; throws InputError naming the source and the column.
  const std::vector<double>& column(const std::string& name) const;
  /// Column names starting with `prefix`, in file order.
  std::vector<std::string> names_with_prefix(const std::string& prefix) const;
  const std::string& source() const { return source_; }

 private:
  std::string source_;
  std::vector<std::string> header_;
  std::vector<std::vector<double>> columns_;
  std::size_t rows_ = 0;
};

}  // namespace safeprio::reports
