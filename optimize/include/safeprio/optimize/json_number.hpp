// Doubles in JSON. Lossless: nlohmann writes finite doubles in shortest
// round-trip form and parses them back exactly; the non-finite values JSON
// cannot hold are spelled "nan", "inf" and "-inf". Used by the optimizers'
// state and by anything that stores it (checkpoints). For reports
// (result.json, results.json, baselines) non-finite values are null instead
// (docs/FORMATS.md).
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <optional>

namespace safeprio::optimize {

nlohmann::json double_to_json(double value);
/// The double `value` holds (a number or one of the three spellings), or
/// nothing when it holds anything else.
std::optional<double> double_from_json_if(const nlohmann::json& value);

/// `value`, or null when it is NaN or infinite (JSON has neither).
nlohmann::json number_or_null(double value);
/// An array of number_or_null(v[i]).
nlohmann::json numbers_or_null(const Eigen::VectorXd& v);

}  // namespace safeprio::optimize
