// Ask/tell constrained optimizers, built by name from a registry.
//
// Parameters are immutable after construction; the search state is a value
// that serializes to JSON (checkpoints, warm starts) and restores exactly.
// Randomness comes only from the seed in OptimizerSettings (see random.hpp).
#pragma once

#include "safeprio/optimize/problem.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace safeprio::optimize {

/// Everything a method is given at construction.
struct OptimizerSettings {
  Bounds bounds;                  ///< the problem's box
  Eigen::VectorXd x0;             ///< start point (feasible for methods that need it)
  Eigen::VectorXd initial_step;   ///< per-coordinate initial step, e.g. 0.1 × box width
  int constraint_count = 0;
  std::uint64_t seed = 1;
  long max_evaluations = 5000;    ///< budget in evaluations (objective or constraint)
  nlohmann::json options = nlohmann::json::object();  ///< method-specific overrides
};

/// Best point found, and the bookkeeping a report needs.
struct OptimizerResult {
  Eigen::VectorXd x_best;                 ///< best feasible point (or best overall if none feasible)
  double f_best = std::numeric_limits<double>::quiet_NaN();
  bool feasible = false;                  ///< x_best satisfies every constraint
  double violation = 0.0;                 ///< Σ max(0, g) at x_best
  long evaluations = 0;                   ///< points told
  long objective_evaluations = 0;         ///< of which the objective was computed
  long constraint_evaluations = 0;        ///< of which the constraints were computed
  long iterations = 0;
  std::vector<std::string> stop_reasons;  ///< empty while running
};

class Optimizer {
 public:
  virtual ~Optimizer() = default;

  virtual std::string name() const = 0;
  /// How the candidates of the next tell() must be evaluated.
  virtual EvaluationMode evaluation_mode() const { return EvaluationMode::kFull; }
  /// True when the method keeps a feasible parent from the first iteration
  /// on, so settings.x0 must be feasible (tell() rejects an infeasible one);
  /// a driver can check the start before spending a run on it.
  virtual bool needs_feasible_start() const { return false; }

  /// Candidates to evaluate next (one or more, each inside the bounds).
  virtual std::vector<Eigen::VectorXd> ask() = 0;
  /// Their evaluations, in the order ask() returned them.
  virtual void tell(const std::vector<Eigen::VectorXd>& candidates,
                    const std::vector<Evaluation>& evaluations) = 0;

  /// Reasons to stop (budget, tolerances, degenerate state); empty = go on.
  virtual std::vector<std::string> stop() const = 0;
  virtual OptimizerResult result() const = 0;

  /// Scalars worth a log column now: "sigma", "axis_ratio", ... (method-specific).
  virtual std::vector<std::pair<std::string, double>> diagnostics() const { return {}; }
  /// Current search distribution, for CMA-ES internals plots (may be empty).
  virtual Eigen::VectorXd mean() const { return {}; }
  virtual Eigen::VectorXd standard_deviations() const { return {}; }

  /// Full search state (incl. RNG) as JSON; set_state restores it exactly.
  virtual nlohmann::json state() const = 0;
  virtual void set_state(const nlohmann::json& state) = 0;
};

using OptimizerFactory = std::function<std::unique_ptr<Optimizer>(const OptimizerSettings&)>;

/// Builds a registered method ("cmaes", "cmaes-vanilla", "cmaes-adaptive",
/// "cmaes11-constrained", "slsqp", ...). Throws std::invalid_argument naming
/// the known methods for an unknown name, and for settings the method rejects
/// (e.g. an infeasible start for cmaes11-constrained is rejected by run()).
std::unique_ptr<Optimizer> make_optimizer(const std::string& name, const OptimizerSettings& settings);
std::vector<std::string> optimizer_names();
void register_optimizer(const std::string& name, OptimizerFactory factory);

/// Observer called after each tell() (log rows, progress).
using IterationCallback = std::function<void(const Optimizer&)>;

/// Serial ask/evaluate/tell loop until stop(): the reference driver for
/// analytic problems (robot problems use engine's batch evaluator instead).
/// Throws std::invalid_argument when the method needs a feasible start and
/// settings.x0 is not feasible.
OptimizerResult run(Optimizer& optimizer, const Problem& problem,
                    const IterationCallback& on_iteration = {});

}  // namespace safeprio::optimize
