// Lossless doubles in JSON: nlohmann writes finite doubles in shortest
// round-trip form and parses them back exactly; the non-finite values JSON
// cannot hold are spelled "nan", "inf" and "-inf". Used by the optimizers'
// state and by anything that stores it (checkpoints).
#pragma once

#include <nlohmann/json.hpp>

#include <optional>

namespace safeprio::optimize {

nlohmann::json double_to_json(double value);
/// The double `value` holds (a number or one of the three spellings), or
/// nothing when it holds anything else.
std::optional<double> double_from_json_if(const nlohmann::json& value);

}  // namespace safeprio::optimize
