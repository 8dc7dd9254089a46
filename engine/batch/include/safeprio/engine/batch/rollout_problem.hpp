// The scenario's rollout as an optimize::Problem.
//
// Sign convention: the robot maximizes φ, optimize/ minimizes f. The flip
// happens in exactly one place, objective_from_fitness (and its inverse for
// reporting), used by RolloutProblem::evaluate.
#pragma once

#include "safeprio/engine/rollout/rollout.hpp"
#include "safeprio/optimize/problem.hpp"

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
///
/// With a robustness section (docs/ROBUSTNESS.md) evaluate() runs the K
/// rollouts of the candidate — rollout 0 nominal, rollout k ≥ 1 on the
/// perturbation of perturbation_seed(robustness.seed, kTraining, k), each
/// with its own worker pool — in parallel on the calling thread's oneTBB
/// arena, and aggregates them (robust_aggregation.hpp).
class RolloutProblem final : public optimize::Problem {
 public:
  /// Borrows `model`, which must outlive the problem (as for Rollout).
  explicit RolloutProblem(const ScenarioModel& model);
  explicit RolloutProblem(ScenarioModel&&) = delete;  // would dangle
  ~RolloutProblem() override;

  std::string name() const override { return model_.scenario().name; }
  int dimension() const override { return model_.scenario().parameter_count(); }
  int constraint_count() const override { return model_.constraint_count(); }
  optimize::Bounds bounds() const override { return model_.scenario().bounds(); }
  std::optional<Eigen::VectorXd> published_start() const override { return model_.scenario().optimizer.start; }

  /// kConstraintsFirst with episode.stop_at_first_violation stops the rollout
  /// at the first violated sample. A diverged rollout is an infeasible
  /// evaluation with its status set.
  optimize::Evaluation evaluate(const Eigen::VectorXd& x, optimize::EvaluationMode mode) const override;
  /// Full rollout (optionally recorded), for reports and replays: the
  /// nominal one (rollout 0) when the scenario is robust.
  RolloutResult rollout(const Eigen::VectorXd& x, const RolloutOptions& options) const;
  /// Rollout k of the robust evaluation (0: nominal); k < rollouts().
  RolloutResult rollout(int k, const Eigen::VectorXd& x, const RolloutOptions& options) const;
  /// True with a robustness section: evaluate() aggregates rollouts().
  bool robust() const { return model_.scenario().robustness.present; }
  /// K: robustness.rollouts, 1 without a robustness section.
  int rollouts() const { return static_cast<int>(perturbations_.size()); }
  /// The perturbation of rollout k (rollout 0's is empty: nominal).
  const Perturbation& perturbation(int k) const { return perturbations_[static_cast<std::size_t>(k)]; }

  /// The robust evaluation in steps, for a scheduler that spreads the
  /// rollouts of candidates itself (BatchEvaluator with remote slots): run
  /// rollouts [begin, end) of a chunk with rollout_options(mode), chunk after
  /// chunk of rollout_chunk(mode), until chunk_ends() or K ran; then
  /// aggregate(). evaluate() does exactly this on its own threads.
  RolloutOptions rollout_options(optimize::EvaluationMode mode) const;
  /// Rollouts per chunk: robustness.chunk with an early stop, K without.
  int rollout_chunk(optimize::EvaluationMode mode) const;
  /// True when the chunk [begin, end) of `results` stops the candidate's
  /// evaluation (a violated rollout, with an early stop).
  bool chunk_ends(const std::vector<RolloutResult>& results, int begin, int end, optimize::EvaluationMode mode) const;
  /// The evaluation from the rollouts that ran (rollout order, a prefix of
  /// whole chunks); counts their steps in simulated_steps().
  optimize::Evaluation aggregate(const std::vector<RolloutResult>& results, optimize::EvaluationMode mode) const;

  const ScenarioModel& model() const { return model_; }
  /// Control steps simulated by all evaluate() calls so far, including those
  /// other processes simulated for this problem (add_simulated_steps).
  long simulated_steps() const;
  /// Counts steps that another process (an MPI worker rank) simulated for
  /// evaluations of this problem.
  void add_simulated_steps(long steps) const;

 private:
  std::unique_ptr<Rollout> acquire(int k) const;
  void release(int k, std::unique_ptr<Rollout> worker) const;
  optimize::Evaluation evaluate_robust(const Eigen::VectorXd& x, optimize::EvaluationMode mode) const;

  const ScenarioModel& model_;
  std::vector<Perturbation> perturbations_;  ///< one per rollout k
  mutable std::mutex mutex_;
  mutable std::vector<std::vector<std::unique_ptr<Rollout>>> idle_;  ///< per rollout k
  mutable long simulated_steps_ = 0;
};

}  // namespace safeprio::engine
