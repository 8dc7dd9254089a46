#include "params.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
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

Eigen::VectorXd checked_params(const engine::Scenario& s, const std::vector<double>& values, const std::string& source) {
  if (static_cast<long>(values.size()) != s.parameter_count())
    throw std::invalid_argument(source + ": expected " + std::to_string(s.parameter_count()) + " parameters (" +
                                std::to_string(s.tasks.size()) + " tasks x " + std::to_string(s.priorities.rbf_per_task) +
                                " RBFs), got " + std::to_string(values.size()));
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double v = values[i];
    if (std::isfinite(v) && v >= s.priorities.lower && v <= s.priorities.upper) continue;
    std::ostringstream message;
    message << source << "[" << i << "]: " << v << " is outside the search box [" << s.priorities.lower << ", "
            << s.priorities.upper << "] (priorities.lower, priorities.upper of " << s.source_file << ")";
    throw std::invalid_argument(message.str());
  }
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

}  // namespace safeprio::cli
