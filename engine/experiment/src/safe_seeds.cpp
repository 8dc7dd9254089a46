#include "safeprio/engine/experiment/safe_seeds.hpp"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace safeprio::engine {
namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& file, const std::string& where, const std::string& what) {
  throw std::invalid_argument(file + (where.empty() ? "" : ": " + where) + ": " + what);
}

json vector_of(const json& v, const std::string& file, const std::string& where, int dimension) {
  if (!v.is_array() || static_cast<int>(v.size()) != dimension)
    fail(file, where, "expected an array of " + std::to_string(dimension) + " numbers");
  for (const auto& x : v)
    if (!x.is_number() || !std::isfinite(x.get<double>())) fail(file, where, "expected finite numbers");
  return v;
}

json from_result(const json& result, const std::string& file, int dimension) {
  json seeds = json::array();
  auto add = [&](const json& v, const std::string& where) {
    json x = vector_of(v, file, where, dimension);
    for (const auto& s : seeds)
      if (s == x) return;
    seeds.push_back(std::move(x));
  };
  if (!result.is_object() || !result.contains("best_params")) fail(file, "best_params", "missing (not a result.json?)");
  if (result.value("violations", 1) == 0) add(result["best_params"], "best_params");
  if (const auto it = result.find("repetitions"); it != result.end() && it->is_array())
    for (std::size_t r = 0; r < it->size(); ++r) {
      const json& rep = (*it)[r];
      if (rep.is_object() && rep.value("violations", 1) == 0 && rep.contains("best_params"))
        add(rep["best_params"], "repetitions[" + std::to_string(r) + "].best_params");
    }
  if (seeds.empty()) fail(file, "", "no best_params without violations to use as a safe seed");
  return seeds;
}

json from_csv(std::istream& in, const std::string& file, int dimension) {
  json seeds = json::array();
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    std::vector<double> values;
    bool numeric = true;
    std::stringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) {
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      if (end == cell.c_str() || cell.find_first_not_of(" \t", static_cast<std::size_t>(end - cell.c_str())) != std::string::npos)
        numeric = false;
      values.push_back(v);
    }
    const std::string where = "line " + std::to_string(number);
    if (!numeric) {
      if (number == 1) continue;  // a header
      fail(file, where, "expected " + std::to_string(dimension) + " comma-separated numbers");
    }
    if (static_cast<int>(values.size()) != dimension)
      fail(file, where, "expected " + std::to_string(dimension) + " numbers, got " + std::to_string(values.size()));
    for (double v : values)
      if (!std::isfinite(v)) fail(file, where, "expected finite numbers");
    seeds.push_back(values);
  }
  if (seeds.empty()) fail(file, "", "no parameter vector");
  return seeds;
}

}  // namespace

json read_safe_seeds(const std::string& file, int dimension) {
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(file, "", "cannot open the safe-seeds file");
  std::stringstream text;
  text << in.rdbuf();
  const std::string content = text.str();
  const std::size_t first = content.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && content[first] == '{') {
    json result;
    try {
      result = json::parse(content);
    } catch (const json::exception& e) {
      fail(file, "", std::string("not valid JSON: ") + e.what());
    }
    return from_result(result, file, dimension);
  }
  std::istringstream lines(content);
  return from_csv(lines, file, dimension);
}

}  // namespace safeprio::engine
