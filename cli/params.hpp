// Priority parameters given to `simulate` and `replay`: read from a
// result.json's best_params or from --params, and checked against the
// scenario (count, finite, inside the search box) with one message and exit
// status 2 for both commands.
#pragma once

#include "safeprio/engine/scenario/params.hpp"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace safeprio::cli {

/// A JSON file; std::invalid_argument "FILE: cannot open" / "FILE: not valid JSON: ...".
nlohmann::json read_json_file(const std::string& path);

/// `best_params` of a parsed result.json as numbers; a missing key, a
/// non-array or a non-number element (null stands for NaN in result.json)
/// throws std::invalid_argument "FILE: best_params[i]: ...".
std::vector<double> best_params_of(const nlohmann::json& result, const std::string& file);

/// The `best_params` of repetition `rep` (0-based, `repetitions[rep]`) of a
/// parsed result.json, checked as best_params_of; a missing list or a `rep`
/// out of its range throws std::invalid_argument "FILE: repetitions...".
std::vector<double> repetition_best_params_of(const nlohmann::json& result, int rep, const std::string& file);

/// The scenario check of parameters (engine/scenario/params.hpp).
using engine::checked_params;

}  // namespace safeprio::cli
