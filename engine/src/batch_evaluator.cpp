#include "safeprio/engine/batch_evaluator.hpp"

#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include <thread>

namespace safeprio::engine {

RolloutProblem::RolloutProblem(std::shared_ptr<const ScenarioModel> model) : model_(std::move(model)) {}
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
  return std::make_unique<Rollout>(*model_);
}

void RolloutProblem::release(std::unique_ptr<Rollout> worker) const {
  std::lock_guard lock(mutex_);
  idle_.push_back(std::move(worker));
}

long RolloutProblem::simulated_steps() const {
  std::lock_guard lock(mutex_);
  return simulated_steps_;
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
      mode == optimize::EvaluationMode::kConstraintsFirst && model_->scenario().episode.stop_at_first_violation;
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

struct BatchEvaluator::Arena {
  explicit Arena(int threads) : arena(threads) {}
  tbb::task_arena arena;
};

BatchEvaluator::BatchEvaluator(const optimize::Problem& problem, int threads)
    : problem_(problem),
      threads_(threads >= 1 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()))),
      arena_(std::make_unique<Arena>(threads_)) {}

BatchEvaluator::~BatchEvaluator() = default;

std::vector<optimize::Evaluation> BatchEvaluator::evaluate(const std::vector<Eigen::VectorXd>& candidates,
                                                           optimize::EvaluationMode mode) const {
  std::vector<optimize::Evaluation> out(candidates.size());
  if (threads_ == 1 || candidates.size() == 1) {
    for (std::size_t i = 0; i < candidates.size(); ++i) out[i] = problem_.evaluate(candidates[i], mode);
    return out;
  }
  arena_->arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, candidates.size(), [&](std::size_t i) { out[i] = problem_.evaluate(candidates[i], mode); });
  });
  return out;
}

void BatchEvaluator::execute(const std::function<void()>& work) const { arena_->arena.execute(work); }

}  // namespace safeprio::engine
