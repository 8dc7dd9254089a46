#include "data/json_fields.hpp"

#include <fstream>
#include <sstream>

namespace safeprio::reports::json_fields {

nlohmann::json parse(const std::string& text, const std::string& source) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(source + ": not valid JSON (" + e.what() + ")");
  }
}

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": missing or unreadable");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

double as_double(const nlohmann::json& v, const std::string& where) {
  if (v.is_null()) return std::numeric_limits<double>::quiet_NaN();
  if (v.is_number()) return v.get<double>();
  if (v.is_string()) {  // some writers spell non-finite values out
    const auto s = v.get<std::string>();
    if (s == "nan" || s == "NaN") return std::numeric_limits<double>::quiet_NaN();
    if (s == "inf" || s == "Infinity") return std::numeric_limits<double>::infinity();
    if (s == "-inf" || s == "-Infinity") return -std::numeric_limits<double>::infinity();
  }
  throw InputError(where + ": expected a number, got " + v.dump());
}

double number(const nlohmann::json& obj, const char* key, const std::string& where, double fallback) {
  const auto it = obj.find(key);
  if (it == obj.end()) return fallback;
  return as_double(*it, where + ": '" + key + "'");
}

long integer(const nlohmann::json& obj, const char* key, const std::string& where, long fallback) {
  const auto it = obj.find(key);
  if (it == obj.end() || it->is_null()) return fallback;
  if (!it->is_number()) throw InputError(where + ": '" + key + "': expected an integer, got " + it->dump());
  return static_cast<long>(it->get<double>());
}

std::uint64_t unsigned_integer(const nlohmann::json& obj, const char* key, const std::string& where) {
  const auto it = obj.find(key);
  if (it == obj.end() || it->is_null()) return 0;
  if (it->is_number_unsigned() || it->is_number_integer()) return it->get<std::uint64_t>();
  throw InputError(where + ": '" + key + "': expected an unsigned integer, got " + it->dump());
}

std::string string(const nlohmann::json& obj, const char* key, const std::string& where, std::string fallback) {
  const auto it = obj.find(key);
  if (it == obj.end() || it->is_null()) return fallback;
  if (!it->is_string()) throw InputError(where + ": '" + key + "': expected a string, got " + it->dump());
  return it->get<std::string>();
}

bool boolean(const nlohmann::json& obj, const char* key, const std::string& where, bool fallback) {
  const auto it = obj.find(key);
  if (it == obj.end() || it->is_null()) return fallback;
  if (!it->is_boolean()) throw InputError(where + ": '" + key + "': expected true or false, got " + it->dump());
  return it->get<bool>();
}

const nlohmann::json& array(const nlohmann::json& obj, const char* key, const std::string& where) {
  const auto it = obj.find(key);
  if (it == obj.end() || !it->is_array()) throw InputError(where + ": '" + key + "': expected an array");
  return *it;
}

}  // namespace safeprio::reports::json_fields
