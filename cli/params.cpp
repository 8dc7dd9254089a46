#include "params.hpp"

#include <fstream>
#include <stdexcept>

namespace safeprio::cli {

nlohmann::json read_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path + ": cannot open");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(path + ": not valid JSON: " + e.what());
  }
}

std::vector<double> best_params_of(const nlohmann::json& result, const std::string& file) {
  if (!result.is_object()) throw std::invalid_argument(file + ": expected a JSON object (a result.json)");
  const auto it = result.find("best_params");
  if (it == result.end()) throw std::invalid_argument(file + ": best_params: missing key");
  if (!it->is_array()) throw std::invalid_argument(file + ": best_params: expected a list of numbers, got " + it->dump());
  std::vector<double> values;
  for (std::size_t i = 0; i < it->size(); ++i) {
    const nlohmann::json& v = (*it)[i];
    if (!v.is_number())
      throw std::invalid_argument(file + ": best_params[" + std::to_string(i) + "]: expected a finite number, got " +
                                  (v.is_null() ? std::string("null (not a number)") : v.dump()));
    values.push_back(v.get<double>());
  }
  return values;
}

}  // namespace safeprio::cli
