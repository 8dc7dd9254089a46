#include "safeprio/optimize/text.hpp"

#include "safeprio/optimize/file_output.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace safeprio::optimize {

std::string format_number(double value, int precision) {
  if (std::isnan(value)) return "nan";
  std::ostringstream out;
  out.precision(precision);
  out << value;
  return out.str();
}

std::string format_cell(double value, int precision) {
  return std::isfinite(value) ? format_number(value, precision) : "n/a";
}

void write_text(const std::filesystem::path& path, const std::string& text) { write_file_atomic(path, text); }

}  // namespace safeprio::optimize
