// Known-safe parameter vectors for the safe-exploration methods
// (`safeprio optimize --safe-seeds FILE`, docs/SAFE_LEARNING.md).
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace safeprio::engine {

/// The parameter vectors of FILE as a JSON array of arrays (the methods'
/// option "safe_seeds"): a run's result.json gives its best_params and every
/// repetition's best_params (those whose full rollout violated nothing), a
/// CSV file one vector per line (comma-separated numbers; a first line that
/// is not numeric is a header). Each vector must have `dimension` finite
/// numbers. Throws std::invalid_argument naming the file, the line or key and
/// what was expected.
nlohmann::json read_safe_seeds(const std::string& file, int dimension);

}  // namespace safeprio::engine
