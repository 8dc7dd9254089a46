#include "safeprio/engine/experiment/start_search.hpp"

#include "safeprio/engine/batch/batch_evaluator.hpp"
#include "safeprio/engine/experiment/experiment.hpp"
#include "safeprio/optimize/optimizer.hpp"

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

namespace safeprio::engine {
namespace {

// The phase-1 objective: the summed violation, and a finite stand-in for a
// NaN one (every constraint of a diverged rollout is already
// kDivergedViolation, finite).
double summed_violation(const optimize::Evaluation& e) {
  const double v = e.violation();
  return std::isfinite(v) ? v : std::numeric_limits<double>::max();
}

StartSearchStep step(long evaluations, const optimize::Evaluation& e) {
  return {evaluations, summed_violation(e), e.violated_count()};
}

}  // namespace

StartSearchResult search_start(const ScenarioModel& model, const StartSearchOptions& options) {
  const Scenario& s = model.scenario();
  const int n = s.parameter_count();
  StartSearchResult out;
  out.given = options.from_zero ? Eigen::VectorXd::Zero(n) : s.optimizer.start;

  optimize::OptimizerSettings settings = optimizer_settings(s, 0);
  settings.x0 = out.given;
  settings.seed = options.seed;
  settings.max_evaluations = options.budget - 1;  // the given start's rollout is the first
  settings.options = nlohmann::json::object();
  std::unique_ptr<optimize::Optimizer> method;
  try {
    if (settings.max_evaluations < 1) throw std::invalid_argument("the budget leaves no evaluation after the start");
    method = optimize::make_optimizer(options.algorithm, settings);
  } catch (const std::invalid_argument& e) {
    throw ScenarioError("start search with " + options.algorithm + " and budget " + std::to_string(options.budget) +
                        ": " + e.what());
  }
  if (method->needs_feasible_start())
    throw ScenarioError("start search: " + options.algorithm +
                        " needs a feasible start itself; use a method that accepts any start (e.g. cmaes)");

  const RolloutProblem problem(model);
  const BatchEvaluator batch(problem, options.threads);
  constexpr auto kFull = optimize::EvaluationMode::kFull;
  out.at_given = batch.evaluate({out.given}, kFull).front();
  out.evaluations = 1;
  out.best = out.given;
  out.at_best = out.at_given;
  out.trace.push_back(step(out.evaluations, out.at_given));
  if (out.at_given.feasible()) {
    out.found = true;
    return out;
  }

  while (method->stop().empty() && out.evaluations < options.budget) {
    const std::vector<Eigen::VectorXd> candidates = method->ask();
    const std::vector<optimize::Evaluation> evaluations = batch.evaluate(candidates, kFull);
    std::vector<optimize::Evaluation> phase1(evaluations.size());
    for (std::size_t i = 0; i < evaluations.size(); ++i) {
      ++out.evaluations;
      phase1[i].f = summed_violation(evaluations[i]);
      if (out.found) continue;
      if (evaluations[i].feasible() || phase1[i].f < summed_violation(out.at_best)) {
        out.best = candidates[i];
        out.at_best = evaluations[i];
        out.found = evaluations[i].feasible();
      }
    }
    out.trace.push_back(step(out.evaluations, out.at_best));
    if (out.found) break;
    method->tell(candidates, phase1);
  }
  return out;
}

}  // namespace safeprio::engine
