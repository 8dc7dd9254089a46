// Rollouts as an optimize::Problem, and batches of them across threads.
//
// Sign convention: the robot maximizes φ, optimize/ minimizes f. The flip
// happens in exactly one place, objective_from_fitness (and its inverse for
// reporting), used by RolloutProblem::evaluate.
#pragma once

#include "safeprio/engine/rollout.hpp"
#include "safeprio/optimize/problem.hpp"

#include <functional>
#include <memory>
#include <mutex>
#include <vector>

namespace safeprio::engine {

/// f = −φ, the optimizer's objective for a fitness.
inline double objective_from_fitness(double fitness) { return -fitness; }
/// φ = −f, the fitness for an optimizer objective.
inline double fitness_from_objective(double objective) { return -objective; }

/// The scenario's rollout as a constrained problem: minimize −φ(π) subject
/// to g(π) ≤ 0 in the priority box. evaluate() is thread-safe: each call
/// borrows a Rollout worker from a pool (created on demand, one per
/// concurrent caller, reused afterwards). A rollout is fully reset, so the
/// result does not depend on which worker ran it.
class RolloutProblem final : public optimize::Problem {
 public:
  explicit RolloutProblem(std::shared_ptr<const ScenarioModel> model);
  ~RolloutProblem() override;

  std::string name() const override { return model_->scenario().name; }
  int dimension() const override { return model_->scenario().parameter_count(); }
  int constraint_count() const override { return model_->constraint_count(); }
  optimize::Bounds bounds() const override { return model_->scenario().bounds(); }
  std::optional<Eigen::VectorXd> published_start() const override { return model_->scenario().optimizer.start; }

  /// kConstraintsFirst with episode.stop_at_first_violation stops the rollout
  /// at the first violated sample. A diverged rollout is an infeasible
  /// evaluation with its status set.
  optimize::Evaluation evaluate(const Eigen::VectorXd& x, optimize::EvaluationMode mode) const override;
  /// Full rollout (optionally recorded), for reports and replays.
  RolloutResult rollout(const Eigen::VectorXd& x, const RolloutOptions& options) const;

  const ScenarioModel& model() const { return *model_; }
  /// Control steps simulated by all evaluate() calls so far.
  long simulated_steps() const;

 private:
  std::unique_ptr<Rollout> acquire() const;
  void release(std::unique_ptr<Rollout> worker) const;

  std::shared_ptr<const ScenarioModel> model_;
  mutable std::mutex mutex_;
  mutable std::vector<std::unique_ptr<Rollout>> idle_;
  mutable long simulated_steps_ = 0;
};

/// Evaluates a batch of candidates on a fixed number of threads (oneTBB).
/// Results are in candidate order and identical for any thread count.
class BatchEvaluator {
 public:
  /// threads < 1 selects the hardware concurrency.
  BatchEvaluator(const optimize::Problem& problem, int threads);
  ~BatchEvaluator();
  BatchEvaluator(const BatchEvaluator&) = delete;
  BatchEvaluator& operator=(const BatchEvaluator&) = delete;

  int threads() const { return threads_; }
  std::vector<optimize::Evaluation> evaluate(const std::vector<Eigen::VectorXd>& candidates,
                                             optimize::EvaluationMode mode) const;
  /// Runs `work` inside this evaluator's thread arena, so that parallel work it
  /// starts (e.g. repetitions, each calling evaluate()) shares the same
  /// `threads()` threads instead of oversubscribing the machine.
  void execute(const std::function<void()>& work) const;

 private:
  const optimize::Problem& problem_;
  int threads_;
  struct Arena;  // the oneTBB arena, kept out of this header
  std::unique_ptr<Arena> arena_;
};

}  // namespace safeprio::engine
