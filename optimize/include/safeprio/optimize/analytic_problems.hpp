// The analytic constrained benchmarks of Arnold & Hansen (2012) used by the
// paper (Sec. IV; docs/PAPER.md §4): g06, g07, g09, g10, HB, TR2, 2.40, 2.41. Each publishes
// x* and f* (feasible to 1e-9 absolute, see analytic_problems.cpp).
#pragma once

#include "safeprio/optimize/problem.hpp"

#include <memory>
#include <string>
#include <vector>

namespace safeprio::optimize {

/// Names in the suite's canonical order.
std::vector<std::string> analytic_problem_names();
/// Builds one by name; throws std::invalid_argument listing the known names.
std::unique_ptr<Problem> make_analytic_problem(const std::string& name);

}  // namespace safeprio::optimize
