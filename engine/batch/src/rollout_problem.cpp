#include "safeprio/engine/batch/rollout_problem.hpp"
#include "safeprio/optimize/fork_join.hpp"

#include "safeprio/engine/batch/robust_aggregation.hpp"

#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace safeprio::engine {

RolloutProblem::RolloutProblem(const ScenarioModel& model) : model_(model) {
  const Scenario& s = model.scenario();
  const int k_count = s.robustness.present ? s.robustness.rollouts : 1;
  perturbations_.resize(static_cast<std::size_t>(k_count));
  for (int k = 1; k < k_count; ++k)
    perturbations_[static_cast<std::size_t>(k)] = sample_perturbation(
        s, model.dof(), perturbation_seed(s.robustness.seed, PerturbationDomain::kTraining, static_cast<std::uint64_t>(k)));
  idle_.resize(perturbations_.size());
}
RolloutProblem::~RolloutProblem() = default;

std::unique_ptr<Rollout> RolloutProblem::acquire(int k) const {
  {
    std::lock_guard lock(mutex_);
    auto& idle = idle_[static_cast<std::size_t>(k)];
    if (!idle.empty()) {
      auto worker = std::move(idle.back());
      idle.pop_back();
      return worker;
    }
  }
  if (k == 0) return std::make_unique<Rollout>(model_);
  return std::make_unique<Rollout>(model_, perturbations_[static_cast<std::size_t>(k)]);
}

void RolloutProblem::release(int k, std::unique_ptr<Rollout> worker) const {
  std::lock_guard lock(mutex_);
  idle_[static_cast<std::size_t>(k)].push_back(std::move(worker));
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
  return rollout(0, x, options);
}

RolloutResult RolloutProblem::rollout(int k, const Eigen::VectorXd& x, const RolloutOptions& options) const {
  if (k < 0 || k >= rollouts()) throw std::out_of_range("RolloutProblem::rollout: no rollout " + std::to_string(k));
  auto worker = acquire(k);
  RolloutResult result = worker->run(x, options);
  release(k, std::move(worker));
  return result;
}

optimize::Evaluation RolloutProblem::evaluate(const Eigen::VectorXd& x, optimize::EvaluationMode mode) const {
  if (model_.scenario().robustness.present) return evaluate_robust(x, mode);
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

// Early stop without a schedule dependence: the rollouts run in fixed chunks
// (in parallel inside a chunk), and only a whole chunk's outcome decides
// whether the next one runs; so which rollouts ran depends on the candidate
// alone, never on the thread count.
optimize::Evaluation RolloutProblem::evaluate_robust(const Eigen::VectorXd& x, optimize::EvaluationMode mode) const {
  const Scenario& s = model_.scenario();
  const RobustnessSpec& b = s.robustness;
  RolloutOptions options;
  options.stop_at_first_violation = mode == optimize::EvaluationMode::kConstraintsFirst && s.episode.stop_at_first_violation;
  const int k_count = rollouts();
  const int chunk = options.stop_at_first_violation ? b.chunk : k_count;
  std::vector<RolloutResult> results(static_cast<std::size_t>(k_count));
  int done = 0;
  while (done < k_count) {
    const int end = std::min(k_count, done + chunk);
    optimize::ForkJoin edges;
    tbb::parallel_for(done, end,
                      edges.task([&](int k) { results[static_cast<std::size_t>(k)] = rollout(k, x, options); }));
    edges.join();
    bool violated = false;
    for (int k = done; k < end; ++k) violated = violated || !results[static_cast<std::size_t>(k)].feasible();
    done = end;
    if (violated && options.stop_at_first_violation) break;
  }
  results.resize(static_cast<std::size_t>(done));
  long steps = 0;
  for (const auto& r : results) steps += r.steps;
  add_simulated_steps(steps);
  return aggregate_rollouts(results, k_count, b.fitness, b.level, mode);
}

}  // namespace safeprio::engine
