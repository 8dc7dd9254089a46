// Priority parameters given from outside an optimizer (`safeprio simulate
// --params`, a result.json's best_params, `safeprio.Problem.evaluate`),
// checked against the scenario with one message for every caller.
#pragma once

#include "safeprio/engine/scenario/scenario.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace safeprio::engine {

/// `values` as parameters of `scenario`: exactly parameter_count() finite
/// values inside the box [lower, upper], else std::invalid_argument naming
/// `source` (a file's "FILE: best_params" or "--params") and the first bad
/// element.
Eigen::VectorXd checked_params(const Scenario& scenario, const std::vector<double>& values, const std::string& source);

}  // namespace safeprio::engine
