// A feasible optimizer.start for a scenario (`safeprio start`, docs/SCENARIOS.md).
//
// The (1+1) methods keep a feasible parent from their first iteration and
// refuse an infeasible start. This is the phase-1 search that finds one: an
// existing method minimizes the summed violation V(π) = Σ_j max(0, g_j(π))
// of full rollouts, unconstrained in the priority box, and the search stops
// at the first candidate with V = 0 (every g_j ≤ 0), or when the budget is
// spent.
#pragma once

#include "safeprio/engine/scenario/scenario_model.hpp"
#include "safeprio/optimize/problem.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace safeprio::engine {

struct StartSearchOptions {
  /// Begin at all-off priorities (every parameter 0, so α_i(t) = S(0) = 0
  /// for every task and time) instead of the scenario's optimizer.start.
  bool from_zero = false;
  /// The phase-1 method: a registered optimizer that accepts an infeasible
  /// start (not cmaes11-constrained). Its initial step is the scenario's
  /// optimizer.exploration × box width; scenario optimizer.options are not
  /// passed (they belong to the scenario's own method).
  std::string algorithm = "cmaes";
  long budget = 1000;  ///< rollouts at most, the one of the given start included
  int threads = 1;     ///< results do not depend on it
  std::uint64_t seed = 1;
};

/// The least summed violation after some evaluations.
struct StartSearchStep {
  long evaluations = 0;
  double violation = 0.0;
  int violated = 0;  ///< constraints violated at that point
};

struct StartSearchResult {
  Eigen::VectorXd given;          ///< where the search began
  optimize::Evaluation at_given;  ///< its full rollout
  bool found = false;             ///< `best` violates nothing
  /// The first feasible candidate (in evaluation order), else the one of least
  /// summed violation.
  Eigen::VectorXd best;
  optimize::Evaluation at_best;
  long evaluations = 0;                ///< rollouts, the one of `given` included
  std::vector<StartSearchStep> trace;  ///< after `given`, then after each iteration
};

/// Runs the phase-1 search on `model`'s scenario. Deterministic: the same
/// seed gives the same result for any thread count. Throws ScenarioError for
/// an unknown method, one that needs a feasible start, or a budget below one
/// of its iterations.
StartSearchResult search_start(const ScenarioModel& model, const StartSearchOptions& options);

}  // namespace safeprio::engine
