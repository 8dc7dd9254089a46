// Pieces shared by the constrained (1+1)-CMA-ES ("cmaes11-constrained") and
// the methods that wrap it ("cmaes11-calibrated", "cmaes11-restarts"): the
// interface they have in common, the split of the options between a wrapper
// and its inner (1+1), and a wrapper's own record of every evaluation across
// its inner runs. Internal to safeprio::optimize (not installed).
#pragma once

#include "optimizer_common.hpp"
#include "safeprio/optimize/cmaes11_constrained.hpp"

#include <string>
#include <vector>

namespace safeprio::optimize::detail {

/// The (1+1) family evaluates constraints first and needs a feasible start.
class Cmaes11FamilyOptimizer : public Optimizer {
 public:
  EvaluationMode evaluation_mode() const override { return EvaluationMode::kConstraintsFirst; }
  bool needs_feasible_start() const override { return true; }
};

/// A wrapper's options: its own keys (`own_keys`) go to `own`, every other key
/// to `inner` (checked by the inner (1+1), see inner_cmaes11_params).
void split_wrapper_options(const nlohmann::json& options, const std::vector<std::string>& own_keys,
                           nlohmann::json& own, nlohmann::json& inner);

/// The inner (1+1)'s parameters for `settings` with `inner_options`: the inner
/// method validates its keys at the wrapper's construction, so that bad options
/// fail there; its std::invalid_argument is prefixed with `method`.
Cmaes11Params inner_cmaes11_params(const OptimizerSettings& settings, const nlohmann::json& inner_options,
                                   const std::string& method);

/// What a wrapper records over all its inner runs: tells, evaluation counts,
/// the best point and its evaluation (told to an inner run started there).
struct WrapperRecord {
  long iterations = 0;
  EvaluationCounts counts;
  BestTracker best;
  Evaluation best_evaluation;

  /// One told evaluation e of x.
  void add(const Eigen::VectorXd& x, const Evaluation& e, int constraint_count);
  /// "max_evaluations" (the budget is spent) and "f_target" (a feasible best with f <= f_target).
  std::vector<std::string> stop(long max_evaluations, double f_target) const;
  OptimizerResult result(std::vector<std::string> stop_reasons) const {
    return make_result(best, counts, iterations, std::move(stop_reasons));
  }
  /// Adds the state header ("method", "n", "m") and "iterations", "counts",
  /// "best", "best_evaluation" to the wrapper's `state` object.
  void write_state(nlohmann::json& state, const std::string& method, long n, int m) const;
  /// Reads "iterations", "counts", "best" and "best_evaluation" back (the
  /// header is checked by check_state_header); std::invalid_argument names `method`.
  void read_state(const nlohmann::json& state, const std::string& method);
};

}  // namespace safeprio::optimize::detail
