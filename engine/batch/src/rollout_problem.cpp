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
  const RolloutResult r = rollout(x, rollout_options(mode));
  {
    std::lock_guard lock(mutex_);
    simulated_steps_ += r.steps;
  }
  optimize::Evaluation e;
  e.g = r.constraints;
  e.status = r.status;
  e.objective_evaluated = r.fitness_computed && !(optimize::constraints_first(mode) && !r.feasible());
  e.f = e.objective_evaluated ? objective_from_fitness(r.fitness) : std::numeric_limits<double>::quiet_NaN();
  return e;
}

RolloutOptions RolloutProblem::rollout_options(optimize::EvaluationMode mode) const {
  RolloutOptions options;
  options.stop_at_first_violation =
      optimize::constraints_first(mode) && model_.scenario().episode.stop_at_first_violation;
  options.margins = mode == optimize::EvaluationMode::kMargins;
  return options;
}

int RolloutProblem::rollout_chunk(optimize::EvaluationMode mode) const {
  return rollout_options(mode).stop_at_first_violation ? model_.scenario().robustness.chunk : rollouts();
}

bool RolloutProblem::chunk_ends(const std::vector<RolloutResult>& results, int begin, int end,
                                optimize::EvaluationMode mode) const {
  if (!rollout_options(mode).stop_at_first_violation) return false;
  for (int k = begin; k < end; ++k)
    if (!results[static_cast<std::size_t>(k)].feasible()) return true;
  return false;
}

optimize::Evaluation RolloutProblem::aggregate(const std::vector<RolloutResult>& results,
                                               optimize::EvaluationMode mode) const {
  long steps = 0;
  for (const auto& r : results) steps += r.steps;
  add_simulated_steps(steps);
  const RobustnessSpec& b = model_.scenario().robustness;
  return aggregate_rollouts(results, rollouts(), b.fitness, b.level, mode);
}

// Early stop without a schedule dependence: the rollouts run in fixed chunks
// (in parallel inside a chunk), and only a whole chunk's outcome decides
// whether the next one runs; so which rollouts ran depends on the candidate
// alone, never on the thread count.
optimize::Evaluation RolloutProblem::evaluate_robust(const Eigen::VectorXd& x, optimize::EvaluationMode mode) const {
  const RolloutOptions options = rollout_options(mode);
  const int k_count = rollouts();
  const int chunk = rollout_chunk(mode);
  std::vector<RolloutResult> results(static_cast<std::size_t>(k_count));
  int done = 0;
  while (done < k_count) {
    const int end = std::min(k_count, done + chunk);
    optimize::ForkJoin edges;
    tbb::parallel_for(done, end,
                      edges.task([&](int k) { results[static_cast<std::size_t>(k)] = rollout(k, x, options); }));
    edges.join();
    const bool stop = chunk_ends(results, done, end, mode);
    done = end;
    if (stop) break;
  }
  results.resize(static_cast<std::size_t>(done));
  return aggregate(results, mode);
}

}  // namespace safeprio::engine
