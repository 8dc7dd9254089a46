#include "safeprio/optimize/text.hpp"

#include <cmath>
#include <fstream>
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

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
  out << text;
  out.close();
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
}

}  // namespace safeprio::optimize
