// Reading typed fields out of result JSON with messages that name the file and key.
#pragma once

#include "safeprio/reports/csv.hpp"

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>

namespace safeprio::reports::json_fields {

/// Parses text as JSON; InputError "source: not valid JSON (...)" otherwise.
nlohmann::json parse(const std::string& text, const std::string& source);
/// Whole file as text; InputError "path: missing ..." otherwise.
std::string read_text(const std::filesystem::path& path);

/// Number at key; `fallback` when absent, NaN for JSON null (how NaN is
/// written), InputError when it is something else.
double number(const nlohmann::json& obj, const char* key, const std::string& where,
              double fallback = std::numeric_limits<double>::quiet_NaN());
long integer(const nlohmann::json& obj, const char* key, const std::string& where, long fallback = 0);
std::uint64_t unsigned_integer(const nlohmann::json& obj, const char* key, const std::string& where);
std::string string(const nlohmann::json& obj, const char* key, const std::string& where, std::string fallback = {});
bool boolean(const nlohmann::json& obj, const char* key, const std::string& where, bool fallback = false);
/// Required array at key.
const nlohmann::json& array(const nlohmann::json& obj, const char* key, const std::string& where);
/// A JSON number or null (NaN) as double.
double as_double(const nlohmann::json& v, const std::string& where);

/// Calls read(element, element_where, i) for each element i of the JSON array
/// `items`, element_where being "<where>[i]"; an element that is not an object
/// is an InputError "<where>[i]: expected an object".
template <class Read>
void for_each_object(const nlohmann::json& items, const std::string& where, Read&& read) {
  for (std::size_t i = 0; i < items.size(); ++i) {
    const auto& e = items[i];
    const std::string w = where + "[" + std::to_string(i) + "]";
    if (!e.is_object()) throw InputError(w + ": expected an object");
    read(e, w, i);
  }
}

}  // namespace safeprio::reports::json_fields
