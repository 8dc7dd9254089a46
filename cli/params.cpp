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

namespace {

std::vector<double> params_of(const nlohmann::json& object, const std::string& where) {
  const auto it = object.find("best_params");
  if (it == object.end()) throw std::invalid_argument(where + "best_params: missing key");
  if (!it->is_array()) throw std::invalid_argument(where + "best_params: expected a list of numbers, got " + it->dump());
  std::vector<double> values;
  for (std::size_t i = 0; i < it->size(); ++i) {
    const nlohmann::json& v = (*it)[i];
    if (!v.is_number())
      throw std::invalid_argument(where + "best_params[" + std::to_string(i) + "]: expected a finite number, got " +
                                  (v.is_null() ? std::string("null (not a number)") : v.dump()));
    values.push_back(v.get<double>());
  }
  return values;
}

void require_object(const nlohmann::json& result, const std::string& file) {
  if (!result.is_object()) throw std::invalid_argument(file + ": expected a JSON object (a result.json)");
}

}  // namespace

std::vector<double> best_params_of(const nlohmann::json& result, const std::string& file) {
  require_object(result, file);
  return params_of(result, file + ": ");
}

std::vector<double> repetition_best_params_of(const nlohmann::json& result, int rep, const std::string& file) {
  require_object(result, file);
  const auto it = result.find("repetitions");
  if (it == result.end() || !it->is_array())
    throw std::invalid_argument(file + ": repetitions: expected a list of repetitions (a result.json of a run)");
  if (rep < 0 || static_cast<std::size_t>(rep) >= it->size())
    throw std::invalid_argument(file + ": repetitions[" + std::to_string(rep) + "]: no such repetition (the run has " +
                                std::to_string(it->size()) + ", numbered from 0)");
  const nlohmann::json& r = (*it)[static_cast<std::size_t>(rep)];
  if (!r.is_object())
    throw std::invalid_argument(file + ": repetitions[" + std::to_string(rep) + "]: expected an object, got " + r.dump());
  return params_of(r, file + ": repetitions[" + std::to_string(rep) + "].");
}

}  // namespace safeprio::cli
