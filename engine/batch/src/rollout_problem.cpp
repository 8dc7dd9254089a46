#include "safeprio/engine/batch/rollout_problem.hpp"

#include <limits>

namespace safeprio::engine {

RolloutProblem::RolloutProblem(const ScenarioModel& model) : model_(model) {}
RolloutProblem::~RolloutProblem() = default;

std::unique_ptr<Rollout> RolloutProblem::acquire() const {
  {
    std::lock_guard lock(mutex_);
    if (!idle_.empty()) {
      auto worker = std::move(idle_.back());
      idle_.pop_back();
      return worker;
    }
  }
  return std::make_unique<Rollout>(model_);
}

void RolloutProblem::release(std::unique_ptr<Rollout> worker) const {
  std::lock_guard lock(mutex_);
  idle_.push_back(std::move(worker));
}

long RolloutProblem::simulated_steps() const {
  std::lock_guard lock(mutex_);
  return simulated_steps_;
}

void RolloutProblem::add_simulated_steps(long steps) const {
  std::lock_guard lock(mutex_);
  simulated_steps_ += steps;
}

RolloutResult RolloutProblem::rollout(const Eigen::VectorXd& x, const RolloutOptions& options) const {
  auto worker = acquire();
  RolloutResult result = worker->run(x, options);
  release(std::move(worker));
  return result;
}

optimize::Evaluation RolloutProblem::evaluate(const Eigen::VectorXd& x, optimize::EvaluationMode mode) const {
  RolloutOptions options;
  options.stop_at_first_violation =
      mode == optimize::EvaluationMode::kConstraintsFirst && model_.scenario().episode.stop_at_first_violation;
  const RolloutResult r = rollout(x, options);
  {
    std::lock_guard lock(mutex_);
    simulated_steps_ += r.steps;
  }
  optimize::Evaluation e;
  e.g = r.constraints;
  e.status = r.status;
  e.objective_evaluated = r.fitness_computed && !(mode == optimize::EvaluationMode::kConstraintsFirst && !r.feasible());
  e.f = e.objective_evaluated ? objective_from_fitness(r.fitness) : std::numeric_limits<double>::quiet_NaN();
  return e;
}

}  // namespace safeprio::engine
